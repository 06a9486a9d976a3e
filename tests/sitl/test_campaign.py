"""The robustness campaign: seeded cases, a plant that differs from the companion's file, the
same records whatever the number of workers, strict JSON and the pass-rate plot."""
import math
import json

import numpy as np
import pytest

from companion.config.vehicle import load_vehicle
from sitl import campaign
from sitl.campaign import draw_cases, inputs_digest, mismatched_plant, run_campaign, run_case, summary
from sitl.cli import main


def test_cases_are_seeded_per_case_and_span_the_ranges():
    a, b = draw_cases("mu_asv", 60, seed=3), draw_cases("mu_asv", 60, seed=3)
    assert a == b and draw_cases("mu_asv", 10, seed=3) == a[:10]      # case i does not depend on N
    assert {c.task for c in a} == {"station", "speed", "heading"}
    assert 0.0 <= min(c.wind_m_s for c in a) < 2.0 and 10.0 < max(c.wind_m_s for c in a) <= 12.0
    assert max(c.wave_hs_m for c in a) <= 0.5 and max(c.current_m_s for c in a) <= 0.5
    assert all(0.8 <= c.mass_scale <= 1.2 and 0.7 <= c.drag_scale <= 1.3 and 0.85 <= c.thrust_scale <= 1.15
               for c in a)
    assert {c.delay_ticks_each_way for c in a} == {3}     # 100 ms of loop delay at 50 Hz, split both ways
    assert all(c.wind_m_s == 0.0 and c.wave_hs_m == 0.0 for c in draw_cases("auv_2dof", 10))


def test_the_plant_differs_from_the_file():
    v = load_vehicle("mu_asv")
    p = mismatched_plant(v, 1.2, 0.7, 1.15)
    assert p.rigid_body.mass_kg == pytest.approx(54.0)
    assert p.damping.x_abs_u_u_kg_m == pytest.approx(-28.0)
    assert p.battery.voltage_v > v.battery.voltage_v        # a stronger T200 runs on more volts
    o = mismatched_plant(load_vehicle("otter"), 1.0, 1.0, 0.85)
    assert o.actuators[0].max_forward_n == pytest.approx(0.85 * 48.0)


def test_a_calm_nominal_case_passes_and_reports_its_numbers():
    c = draw_cases("otter", 2)[0]
    from dataclasses import replace
    calm = replace(c, wind_m_s=0.0, wave_hs_m=0.0, current_m_s=0.0, mass_scale=1.0, drag_scale=1.0, thrust_scale=1.0)
    r = run_case(calm)
    assert r["passed"], r
    assert r["metrics"]["overshoot_pct"] <= 10.0 and r["metrics"]["settling_s"] <= 30.0


def test_same_records_on_one_or_two_workers_and_strict_json(tmp_path, capsys):
    one = run_campaign(["otter"], 4, seed=5, workers=1)
    two = run_campaign(["otter"], 4, seed=5, workers=2)
    assert json.dumps(one, default=float) == json.dumps(two, default=float)
    s = summary(one)
    assert s["otter"]["cases"] == 4 and 0.0 <= s["otter"]["pass_rate"] <= 1.0
    # chatter: each step's record and the summary carry the thrusters' PWM std at steady state
    stds = sorted(r["metrics"]["thruster_pwm_std_us"] for r in one if r["case"]["task"] == "speed")
    assert stds and all(0.0 < x < 400.0 for x in stds) and all("pwm_change_us_tick" in r["metrics"] for r in one)
    assert s["otter"]["by_task"]["speed"]["median_pwm_std_us"] == pytest.approx(float(np.median(stds)))
    assert "slow_pwm_std_us" not in one[0]["metrics"]   # the otter has no slow drive
    assert main(["evaluate", "--campaign", "2", "--vehicles", "otter", "--json", "--out", str(tmp_path)]) == 0
    doc = json.loads(capsys.readouterr().out)       # strict: no Infinity or NaN
    assert doc["summary"]["otter"]["cases"] == 2 and len(doc["records"]) == 2
    assert (tmp_path / "pass_rate.png").stat().st_size > 5_000
    assert json.loads((tmp_path / "campaign.json").read_text())["summary"] == doc["summary"]
    # the results store beside it: a header and every case once, the records the JSON printed
    lines = [json.loads(x) for x in (tmp_path / "results.jsonl").read_text().splitlines()]
    assert lines[0] == {"store": "sitl campaign", "vehicles": ["otter"], "n": 2, "seed": 1,
                        "inputs": inputs_digest(["otter"])}
    stored = {tuple(k): r for doc_ in lines[1:] for k, r in zip(doc_["keys"], doc_["records"])}
    assert sorted(stored) == [("otter", 0), ("otter", 1)]
    assert [stored[("otter", i)]["passed"] for i in (0, 1)] == [r["passed"] for r in doc["records"]]


def test_campaign_refuses_an_unknown_vehicle(capsys):
    assert main(["evaluate", "--campaign", "3", "--vehicles", "boaty"]) == 2
    assert "vehicles among" in capsys.readouterr().err


def test_the_judging_window_follows_the_waves_as_the_boat_meets_them():
    """Tp 3.2 s waves from the north: at rest 2 Tp = 6.4 s; running before them at 2 m/s it
    meets them every 2 pi / (omega_p - omega_p^2 U / g) = 5.2 s (window 10 s, the cap); heading
    into them every 2.3 s (window 4.6 s); a boat surfing at their speed is capped at 10 s; calm: 3 s."""
    from sitl.campaign import mean_window_s
    from sitl.environment import EnvironmentConfig
    sea = EnvironmentConfig(wave_hs_m=0.4, wave_peak_period_s=3.2, wind_from_deg=0.0)
    w = 2 * math.pi / 3.2
    assert mean_window_s(sea) == pytest.approx(6.4)
    assert mean_window_s(sea, 180.0, 2.0) == 10.0
    assert mean_window_s(sea, 0.0, 2.0) == pytest.approx(2 * 2 * math.pi / (w + w * w * 2.0 / 9.80665), rel=1e-6)
    assert mean_window_s(sea, 180.0, 9.80665 / w) == 10.0
    assert mean_window_s(EnvironmentConfig()) == 3.0


def test_station_heading_is_judged_on_its_mean_over_two_wave_periods_and_the_raw_figure_recorded():
    """Holding station off the waves a 2 m board yaws at the wave period; like the speed and heading
    steps, the hold's heading is judged on its moving mean (the raw p95 recorded beside it), the
    position raw.  A synthetic hold: on the point, the heading swinging +-6 deg at Tp 3.2 s."""
    from dataclasses import replace
    from companion.guidance import Setpoint
    from sitl.closed_loop import Trace
    case = replace(next(c for c in draw_cases("mu_asv", 3) if c.task == "station"), wind_from_deg=0.0)
    t = np.arange(0.0, 120.0, 0.02)
    state = np.zeros((len(t), 8))
    state[:, 2] = np.radians(6.0) * np.sin(2 * np.pi * t / 3.2)
    pwm = np.full((len(t), 3), 1500.0)
    sp = Setpoint(step_index=0, hold_north_m=0.0, hold_east_m=0.0, heading_rad=0.0)
    tr = Trace(t, state, pwm, [sp] * len(t), [{"weather_heading": 0.0}] * len(t))
    n = int(round(2 * 3.2 * 50))          # two wave periods of ticks, as run_case takes them at rest
    met, checks = campaign._judge(case, campaign.VEHICLES["mu_asv"], tr, n, load_vehicle("mu_asv"))
    assert met["p95_deg_raw"] == pytest.approx(6.0 * np.sin(np.radians(0.95 * 90.0)), abs=0.1)   # p95 of |sin|
    assert met["p95_deg"] < 0.1 and checks["heading"] and met["p95_m"] == 0.0


def test_a_step_under_way_is_judged_after_a_lead_in_at_cruise():
    """The heading step starts from a boat at cruise, its drive trimmed (the mu_asv's 13.6 s
    drive: 60 s), and only the step is judged (in calm water it then meets the targets)."""
    from dataclasses import replace
    c = replace(next(c for c in draw_cases("mu_asv", 6) if c.task == "heading"), wind_m_s=0.0, wave_hs_m=0.0,
                current_m_s=0.0, mass_scale=1.0, drag_scale=1.0, thrust_scale=1.0)
    steps, _ = campaign._mission(c, campaign.VEHICLES["mu_asv"])
    assert [s["name"] for s in steps] == ["cruise", "heading"] and steps[0]["duration_s"] == 60.0
    r = run_case(c)
    assert r["passed"], r
    assert r["metrics"]["overshoot_pct"] <= 10.0 and r["metrics"]["settling_s"] <= 20.0


def _reachable_m_s(case) -> float:
    """The most speed over the ground the case's plant makes at full thrust, heading 0 in its
    current: thrust = |X_|u|u|| u_r^2 at the water speed u_r."""
    v = mismatched_plant(load_vehicle("auv_2dof"), case.mass_scale, case.drag_scale, case.thrust_scale)
    u_r = math.sqrt(v.actuators[0].max_forward_n / -v.damping.x_abs_u_u_kg_m)
    return u_r + case.current_m_s * math.cos(math.radians(case.current_to_deg))


def test_the_auv_campaign_rolls_at_the_rate_asked_and_fails_only_where_its_propeller_cannot():
    """The first 20 of `sitl evaluate --campaign`'s AUV cases (seed 1; 18 of 20 pass): every roll
    case within 2 % of 10 deg/s (before the fins' lag was modelled, the observer had a rate and the
    predictor took the model at the end of each tick: 5 of 10 failed, up to 29 % fast on fins
    weaker than the file), and the only failures are plants whose propeller at full thrust cannot
    make the 1.5 m/s against their current (cases 2 and 15 here: 1.34 and 1.42 m/s at most)."""
    records = run_campaign(["auv_2dof"], 20, seed=1, workers=1)
    roll = [r for r in records if r["case"]["task"] == "roll"]
    assert len(roll) == 10
    assert all(abs(r["metrics"]["roll_rate_deg_s"] / 10.0 - 1.0) <= 0.02 for r in roll), \
        [round(r["metrics"]["roll_rate_deg_s"], 2) for r in roll]
    cases = draw_cases("auv_2dof", 20, seed=1)
    # within the steady band of whichever task: 3 % (roll's surge), 2 % (speed)
    out_of_thrust = {c.index for c in cases if _reachable_m_s(c) < 1.5 * (0.97 if c.task == "roll" else 0.98)}
    failed = {r["case"]["index"] for r in records if not r["passed"]}
    assert failed == out_of_thrust and len(failed) <= 2, (failed, out_of_thrust)


def _passed(vehicle: str, task: str, n: int, seed: int = 1) -> int:
    """Cases passed of the first n of ``task`` in ``sitl evaluate --campaign``'s own draw (seed 1)."""
    cases = [c for c in draw_cases(vehicle, len(campaign.VEHICLES[vehicle].tasks) * n, seed) if c.task == task][:n]
    return sum(run_case(c)["passed"] for c in cases)


def test_the_otter_speed_loop_holds_the_campaigns_speed_steps():
    """The otter's speed loop at eta/phi 0.25 /s (0.5 /s, on a GPS speed about 1 s late, pushed with
    the waves' surge): on the first 20 speed cases of seed 1, 15 pass (14 at 0.5 /s; on the first
    40, 29 against 26)."""
    from companion.config.controller import CONTROLLER_DIR
    assert "surge: {law: dob, eta: 0.15, phi: 0.6," in (CONTROLLER_DIR / "otter_surge_heading.yaml").read_text()
    assert _passed("otter", "speed", 20) >= 15


def test_the_touristant_rudder_loop_holds_heading_steps_in_the_campaign():
    """The touristant's yaw-rate loop at eta/phi 0.33 /s (2 /s threw the rate-limited rudder
    bang-bang in following seas): 16 of the first 20 heading cases of seed 1 (35 of the first 40,
    34 at 2 /s)."""
    assert _passed("touristant", "heading", 20) >= 16


def test_the_mu_asv_heading_steps_in_the_campaign():
    """The mu_asv's yaw observer at 1.6 rad/s with its estimate filtered over 0.05 s: turning
    into a strong wind changes the wind's moment faster than the former 0.8 rad/s followed, and
    the bow overshot (case 164, 9.9 m/s: 18 %, now 11 %; case 20: 19 %, now 9 %).  14 of the
    first 20 heading cases of seed 1 pass (10 before; 52 of 66 against 48)."""
    assert _passed("mu_asv", "heading", 20) >= 14


def test_the_mu_asv_speed_steps_in_the_campaign():
    """The mu_asv's surge loop on each GPS fix's own velocity along the heading (surge_measurement
    gps_fix): in beam seas the hull yaws +-15-20 deg at the wave period, and the filter's velocity
    rotated by that heading read the surge 2 % high (case 139: 0.996 against 0.975 m/s), so the
    boat ran slow and left the 5 % band.  17 of the first 20 speed cases of seed 1 pass (14 on the
    filtered surge; of 66: 52 against 43, seed 2 44 against 41)."""
    assert _passed("mu_asv", "speed", 20) >= 17


def test_the_mu_asv_mains_do_not_answer_the_waves_coriolis_force_under_way(monkeypatch):
    """Case 46 (speed step, Hs 0.14 m on the quarter): the hull yaws +-20 deg at the wave period
    with +-0.4 m/s of sway, and the surge loop's feed-forward of (m + X_vr) v r, overdriven x6.8 to
    the 2 s drive, swung the mains over +-114 us (std at steady state).  Filtered at the drive's 2 s
    (``surge.coupling_filter_s``) the mains' std is 20 us, the step's figures as before (of the
    campaign's 133 steps: mains std median 49 -> 24 us (heading), 56 -> 28 us (speed), cases over
    60 us 61 -> 15, speed steps passed 53 -> 56)."""
    from dataclasses import replace

    case = draw_cases("mu_asv", 47, seed=1)[46]
    assert case.task == "speed"
    shipped = run_case(case)["metrics"]
    original = campaign.load_controller

    def unfiltered(name):
        cfg = original(name)
        return replace(cfg, surge=replace(cfg.surge, coupling_filter_s=0.0))

    monkeypatch.setattr(campaign, "load_controller", unfiltered)
    before = run_case(case)["metrics"]
    assert shipped["slow_pwm_std_us"] < 30.0 and before["slow_pwm_std_us"] > 90.0, (shipped, before)
    assert abs(shipped["steady_pct"] - before["steady_pct"]) < 0.6, (shipped, before)


def test_a_failure_with_the_actuators_at_their_end_stops_is_counted_as_such():
    from sitl.campaign import saturated_share, text_summary
    pwm = np.full((100, 3), 1500.0)
    pwm[:10, 2] = 1900.0           # the bow at full one way for 10 ticks
    pwm[10:15, 0] = 1100.0         # a main full astern for 5 more
    pwm[15:20, 1] = 1899.0         # short of the stop: not counted
    assert saturated_share(pwm) == pytest.approx(0.15)

    def rec(passed, share):
        return {"case": {"vehicle": "mu_asv", "task": "heading"}, "passed": passed,
                "checks": {"settling": passed}, "metrics": {"saturated_share": share, "thruster_pwm_std_us": 80.0}}

    s = summary([rec(False, 0.09), rec(False, 0.01), rec(True, 0.2)])
    assert s["mu_asv"]["by_task"]["heading"]["failed_saturated"] == 1    # failed, and at the stops >= 5 %
    assert "settling 2 (1 of the failed at an actuator's end stop)" in text_summary(s, 1.0)


def test_ideal_takes_out_only_the_parts_named_and_says_so(capsys):
    from sitl.campaign import Ideal, parse_ideal
    drawn = draw_cases("mu_asv", 6, seed=1)
    ideal = draw_cases("mu_asv", 6, seed=1, ideal=parse_ideal("sensors,delay,plant"))
    for a, b in zip(drawn, ideal):
        assert (b.gps_noise_scale, b.attitude_noise_scale, b.delay_ticks_each_way) == (0.0, 0.0, 0)
        assert (b.mass_scale, b.drag_scale, b.thrust_scale) == (1.0, 1.0, 1.0)
        assert (b.wind_m_s, b.wind_from_deg, b.wave_hs_m, b.current_m_s) == (a.wind_m_s, a.wind_from_deg,
                                                                            a.wave_hs_m, a.current_m_s)
    sea = draw_cases("mu_asv", 6, seed=1, ideal=frozenset({Ideal.WAVES, Ideal.WIND, Ideal.CURRENT}))
    assert all(c.wave_hs_m == c.wind_m_s == c.current_m_s == 0.0 for c in sea)
    assert [c.gps_noise_scale for c in sea] == [c.gps_noise_scale for c in drawn]
    with pytest.raises(ValueError, match="unknown noise .*allowed: sensors, delay, plant, waves, wind, current"):
        parse_ideal("sensors,noise")
    assert main(["evaluate", "--campaign", "2", "--vehicles", "otter", "--ideal", "gps"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--ideal 'gps': unknown gps (allowed:" in err[0]
    assert main(["evaluate", "--ideal", "waves"]) == 2
    assert capsys.readouterr().err.strip() == "sitl evaluate: --ideal is for the campaign: add --campaign N"
    assert main(["evaluate", "--campaign", "2", "--vehicles", "otter", "--ideal", "waves", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["ideal"] == ["waves"] and all(r["case"]["wave_hs_m"] == 0.0 for r in doc["records"])


def test_a_quartering_sea_fails_the_otters_speed_step_and_without_its_waves_it_passes():
    """Otter case 144 (seed 1): 3.3 m/s wind and Hs 0.17 m from 134 deg, on the quarter of a boat
    heading north.  The waves yaw the catamaran; its differential swings end to end chasing them and
    the speed's 2-period mean leaves the 5 % band for 42 s.  The same case without waves (--ideal
    waves) settles in 4.3 s with 11 us of PWM std.  With perfect sensors and no delay (--ideal
    sensors,delay) it settles in 5 s, its differential still swinging 270 us: each of the two alone
    leaves it failing (42-58 s), together they give the speed's mean its margin, not the thrusters
    their calm."""
    from sitl.campaign import parse_ideal
    case = draw_cases("otter", 145, seed=1)[144]
    drawn = run_case(case)
    assert not drawn["passed"] and drawn["metrics"]["settling_s"] > 40.0
    assert drawn["metrics"]["thruster_pwm_std_us"] > 250.0
    calm = run_case(draw_cases("otter", 145, seed=1, ideal=parse_ideal("waves"))[144])
    assert calm["passed"] and calm["metrics"]["settling_s"] < 6.0 and calm["metrics"]["thruster_pwm_std_us"] < 20.0
    informed = run_case(draw_cases("otter", 145, seed=1, ideal=parse_ideal("sensors,delay"))[144])
    assert informed["passed"] and informed["metrics"]["settling_s"] < 6.0
    assert informed["metrics"]["thruster_pwm_std_us"] > 250.0
    for part in ("sensors", "delay"):
        assert run_case(draw_cases("otter", 145, seed=1, ideal=parse_ideal(part))[144])["metrics"]["settling_s"] > 40.0


def test_an_idealised_run_does_not_resume_from_the_drawn_cases_store(tmp_path, capsys):
    assert main(["evaluate", "--campaign", "1", "--vehicles", "otter", "--out", str(tmp_path)]) == 0
    capsys.readouterr()
    assert main(["evaluate", "--campaign", "1", "--vehicles", "otter", "--ideal", "waves", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "results.jsonl" in err[0]
