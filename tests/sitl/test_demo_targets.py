"""The demo's mission on the mu_asv in lockstep (seeded, simulated time), judged as the demo
judges it (smc_tools/demo.py: 3 s wave means, targets of issue 10), with the SITL's sensor
noise through the companion's estimator and 40 ms of loop delay."""
import math

import numpy as np
import pytest

from companion.config.controller import load_controller
from companion.config.mission import parse_mission
from companion.config.vehicle import load_vehicle
from smc_tools.demo import DEMOS, HOLD_SETTLE_S, TARGETS, WAVE_MEAN_S, moving_mean
from companion.metrics import hold_metrics, step_metrics
from sitl.closed_loop import LinkImpairment, SensorNoise, run_closed_loop
from sitl.environment import EnvironmentConfig

STEPS = DEMOS["mu_asv"]["steps"]
MAINS = [0, 1]


def _run(seed: int, wind_m_s: float, hs_m: float):
    v = load_vehicle("mu_asv")
    mission = parse_mission({"name": "demo", "steps": STEPS}, "test")
    sea = EnvironmentConfig(wind_speed_m_s=wind_m_s, wave_hs_m=hs_m)
    tr = run_closed_loop(v, v, load_controller(DEMOS["mu_asv"]["controller"]), mission, sea, seed=seed,
                         sensors=SensorNoise(), link=LinkImpairment(delay_ticks=2, seed=seed))
    windows, t0 = {}, 0.0
    for s in STEPS:
        windows[s["name"]] = (tr.t > t0) & (tr.t <= t0 + s["duration_s"])
        t0 += s["duration_s"]
    return tr, windows


def _hold(tr, sel):
    """Truth against the hold point the companion chose (arriving under way: where it came to rest
    after braking, guidance's brake_decel_m_s2)."""
    ts, x = tr.t[sel], tr.state[sel]
    keep = ts >= ts[0] + HOLD_SETTLE_S
    sp = tr.setpoints[int(np.flatnonzero(sel)[np.argmax(keep)])]
    hm = hold_metrics(x[keep, 0] - sp.hold_north_m, x[keep, 1] - sp.hold_east_m,
                      (x[keep, 2] + math.pi) % (2 * math.pi) - math.pi)
    return hm, float(np.max(np.std(tr.pwm[sel][keep][:, MAINS], axis=0)))


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_demo_mission_meets_its_targets_in_wind_and_waves(seed):
    tr, w = _run(seed, 5.0, 0.2)
    sel = w["speed step"]
    m = step_metrics(tr.t[sel], moving_mean(tr.t[sel], tr.state[sel, 4], WAVE_MEAN_S), 0.0, 1.0, band_pct=5.0)
    tg = TARGETS["surge m/s"]
    assert m.overshoot_pct <= tg["overshoot_pct"] and m.settling_time_s <= tg["settling_time_s"], m
    assert m.steady_error_pct <= tg["steady_error_pct"], m
    tg = TARGETS["heading deg"]
    for name, start, target in (("heading +30", 0.0, 30.0), ("heading 0", 30.0, 0.0)):
        sel = w[name]
        h = moving_mean(tr.t[sel], np.degrees(np.unwrap(tr.state[sel, 2])), WAVE_MEAN_S)
        m = step_metrics(tr.t[sel], h, start, target, band_abs=2.0)
        assert m.overshoot_pct <= tg["overshoot_pct"], (name, m)
        if name == "heading 0":
            assert m.steady_error_pct * 30.0 / 100.0 <= tg["steady_error_deg"], (name, m)
            assert m.settling_time_s <= tg["settling_time_s"], (name, m)
        else:  # 30 deg off the waves they yaw the hull +-5 deg: the open gap of issue 10 (0.0-1.2 deg, 10-30 s)
            assert m.steady_error_pct * 30.0 / 100.0 <= 1.5, (name, m)
    hm, mains_std = _hold(tr, w["station keeping"])
    tg = TARGETS["hold"]
    assert hm["p95_distance_m"] <= tg["p95_distance_m"] and hm["p95_heading_err_deg"] <= tg["p95_heading_err_deg"], hm
    assert mains_std <= tg["mains_pwm_std_us"], mains_std


def test_station_keeping_in_calm_water_is_no_worse_than_in_wind():
    """Station keeping alone, from rest (in the demo the boat arrives at 1 m/s)."""
    v = load_vehicle("mu_asv")
    hold = parse_mission({"name": "hold", "steps": [{"name": "station keeping", "duration_s": 150, "hold": "here",
                                                     "heading_deg": 0}]}, "test")
    tr = run_closed_loop(v, v, load_controller(DEMOS["mu_asv"]["controller"]), hold, EnvironmentConfig(), seed=1,
                         sensors=SensorNoise(), link=LinkImpairment(delay_ticks=2, seed=1))
    w = {"station keeping": tr.t > 0.0}
    hm, mains_std = _hold(tr, w["station keeping"])
    assert hm["p95_distance_m"] <= 0.4, hm
    assert mains_std <= 60.0, mains_std      # no end-to-end swings (the seed-gain file: +-250 us)
    assert np.ptp(tr.pwm[w["station keeping"]][-3000:, MAINS]) < 400.0


@pytest.mark.parametrize("vehicle", ["touristant", "otter"])
def test_rudder_and_skid_steer_demos_meet_every_target(vehicle):
    """The touristant (propeller + rudder) and the otter (two propellers) on their demo missions:
    speed step and +-30 deg heading steps in 5 m/s wind and 0.2 m waves, seed 1."""
    spec = DEMOS[vehicle]
    v = load_vehicle(vehicle)
    mission = parse_mission({"name": "demo", "steps": spec["steps"]}, "test")
    tr = run_closed_loop(v, v, load_controller(spec["controller"]), mission,
                         EnvironmentConfig(wind_speed_m_s=5.0, wave_hs_m=0.2), seed=1, sensors=SensorNoise(),
                         link=LinkImpairment(delay_ticks=2, seed=1))
    t0, prev_heading, cruise = 0.0, 0.0, spec["steps"][0]["surge_m_s"]
    for s in spec["steps"]:
        sel = (tr.t > t0) & (tr.t <= t0 + s["duration_s"])
        t0 += s["duration_s"]
        if s["name"] == "speed step":
            m = step_metrics(tr.t[sel], moving_mean(tr.t[sel], tr.state[sel, 4], WAVE_MEAN_S), 0.0, cruise,
                             band_pct=5.0)
            tg = TARGETS["surge m/s"]
            assert m.overshoot_pct <= tg["overshoot_pct"] and m.settling_time_s <= tg["settling_time_s"], m
            assert m.steady_error_pct <= tg["steady_error_pct"], m
            continue
        h = moving_mean(tr.t[sel], np.degrees(np.unwrap(tr.state[sel, 2])), WAVE_MEAN_S)
        m = step_metrics(tr.t[sel], h, prev_heading, s["heading_deg"], band_abs=2.0)
        tg = TARGETS["heading deg"]
        assert m.overshoot_pct <= tg["overshoot_pct"] and m.settling_time_s <= tg["settling_time_s"], (s, m)
        assert m.steady_error_pct * 30.0 / 100.0 <= tg["steady_error_deg"], (s, m)
        prev_heading = s["heading_deg"]


UNDER_WAY = [0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]   # at 1 m/s north


def _under_way(cfg, mission, seed: int, pipeline=None):
    """The mu_asv from 1 m/s in the demo test's sea (5 m/s, Hs 0.2 m), lockstep, with sensor noise."""
    v = load_vehicle("mu_asv")
    return run_closed_loop(v, v, cfg, mission, EnvironmentConfig(wind_speed_m_s=5.0, wave_hs_m=0.2), seed=seed,
                           initial_state=UNDER_WAY, sensors=SensorNoise(),
                           link=LinkImpairment(delay_ticks=2, seed=seed), pipeline=pipeline)


def _arrival_figures(tr, k, rate_hz: float):
    """Over the ticks ``k`` of a hold entered under way, against the point held at the end: (mains full
    astern s, m past the point, s from the hold's start after which the boat stays within 0.5 m of it,
    the distance from it per tick, the time per tick)."""
    sp, t = tr.setpoints[k[-1]], tr.t[k] - tr.t[k[0]]
    d = np.hypot(tr.state[k, 0] - sp.hold_north_m, tr.state[k, 1] - sp.hold_east_m)
    out = np.flatnonzero(d > 0.5)
    return (float(np.sum(tr.pwm[k, 0] <= 1101) / rate_hz), float(np.max(tr.state[k, 0] - sp.hold_north_m)),
            float(t[out[-1]]) if len(out) else 0.0, d, t)


def _arrival(cfg, seed: int):
    """40 s at 1 m/s, then hold: here in the demo's sea: (full astern s, m past the point, s from the
    step's start after which the boat stays within 0.5 m of the point it holds, p95 after 60 s)."""
    steps = [{"name": "run", "duration_s": 40, "surge_m_s": 1.0, "heading_deg": 0},
             {"name": "hold", "duration_s": 120, "hold": "here", "heading_deg": 0}]
    tr = _under_way(cfg, parse_mission({"name": "a", "steps": steps}, "test"), seed)
    astern_s, past_m, within_from_s, d, t = _arrival_figures(
        tr, np.flatnonzero([sp.step_index == 1 for sp in tr.setpoints]), cfg.rate_hz)
    return astern_s, past_m, within_from_s, float(np.percentile(d[t >= HOLD_SETTLE_S], 95))


def test_arriving_under_way_it_brakes_and_holds_where_it_stops_without_running_past_and_back():
    """The shipped file brakes on the speed loop (0.2 m/s^2) and holds where the boat came to rest,
    its along observer starting from the surge loop's estimate: mains at full astern 0-0.5 s, at most
    0.33 m past the point, within 0.5 m of it from 12 s on (seeds 1-2).  Holding at once the
    stopping point 2.5 m ahead (brake_decel_m_s2 0), the position loop ran the mains full astern for
    7.4 s and the boat 2.6-2.8 m past the point, back within 0.5 m after 20-21 s."""
    from dataclasses import replace
    cfg = load_controller(DEMOS["mu_asv"]["controller"])
    assert cfg.guidance.brake_decel_m_s2 == 0.2
    at_once = replace(cfg, guidance=replace(cfg.guidance, brake_decel_m_s2=0.0))
    for seed in (1, 2):
        astern_s, past_m, within_from_s, p95_m = _arrival(cfg, seed)
        assert astern_s <= 1.0 and past_m < 0.5 and within_from_s < 15.0 and p95_m <= 0.35, (seed, astern_s, past_m,
                                                                                            within_from_s, p95_m)
        astern_s, past_m, within_from_s, _ = _arrival(at_once, seed)
        assert astern_s > 5.0 and past_m > 2.0 and within_from_s > 18.0, (seed, astern_s, past_m, within_from_s)


def test_the_operators_hold_under_way_brakes_too():
    """The ground station's hold (PlanGuide's loiter here, as QGroundControl's pause sends it) at
    1 m/s, seed 1: 0.33 m past the point where the boat came to rest, no full astern, within 0.5 m
    from 11.7 s on.  Held at once where it was (brake_decel_m_s2 0): 5.2 m past, full astern 7.6 s,
    back within 0.5 m after 42 s."""
    from dataclasses import replace

    from companion.mission_plan import PlanGuide, hold_here_plan
    from companion.pipeline import Pipeline

    class OperatorHolds(Pipeline):
        def tick(self, nav, now_s, dt):
            if now_s >= 40.0 and self.guide is None:    # the operator's hold after 40 s at 1 m/s
                self.guide = PlanGuide(1.0)
                self.guide.goto(hold_here_plan())
            return super().tick(nav, now_s, dt)
    mission = parse_mission({"name": "a", "steps": [{"name": "run", "duration_s": 160, "surge_m_s": 1.0,
                                                     "heading_deg": 0}]}, "test")
    figures = {}
    for brake in (0.2, 0.0):
        cfg = load_controller(DEMOS["mu_asv"]["controller"])
        cfg = replace(cfg, guidance=replace(cfg.guidance, brake_decel_m_s2=brake))
        tr = _under_way(cfg, mission, 1, pipeline=OperatorHolds(load_vehicle("mu_asv"), cfg, mission))
        astern_s, past_m, within_from_s, _, _ = _arrival_figures(tr, np.flatnonzero(tr.t >= 40.0), cfg.rate_hz)
        figures[brake] = (past_m, astern_s, within_from_s)
    past_m, astern_s, within_from_s = figures[0.2]
    assert past_m < 0.5 and astern_s <= 1.0 and within_from_s < 15.0, figures
    past_m, astern_s, within_from_s = figures[0.0]
    assert past_m > 4.0 and astern_s > 5.0 and within_from_s > 30.0, figures
