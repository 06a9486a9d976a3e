"""Station keeping across a current (lockstep, seeded): the mu_asv's only lateral force is a bow
thruster that also yaws it, so held on a fixed heading it is swept away; weathervaning (the
heading turned until the lateral position loop asks for no force: ``weathervane_law: position``)
holds it, also across a current too weak for the former law (the bow along the force that
cancels the observers' estimates, once 5 N of it is across the bow) to turn at all."""
import math
from dataclasses import replace

import numpy as np

from companion.config.controller import load_controller
from companion.config.mission import parse_mission
from companion.config.vehicle import load_vehicle
from sitl.closed_loop import LinkImpairment, SensorNoise, run_closed_loop
from sitl.environment import EnvironmentConfig

HOLD = parse_mission({"name": "hold", "steps": [{"name": "hold", "duration_s": 150, "hold": "here",
                                                  "heading_deg": 0}]}, "test")
BEAM_CURRENT = EnvironmentConfig(current_speed_m_s=0.4, current_to_deg=90.0, wind_speed_m_s=3.0, wave_hs_m=0.1)


def _hold(cfg, sea=BEAM_CURRENT, seed=1):
    v = load_vehicle("mu_asv")
    tr = run_closed_loop(v, v, cfg, HOLD, sea, seed=seed, sensors=SensorNoise(),
                         link=LinkImpairment(delay_ticks=2, seed=seed))
    sp, keep = tr.setpoints[0], tr.t > 60.0
    d = np.hypot(tr.state[keep, 0] - sp.hold_north_m, tr.state[keep, 1] - sp.hold_east_m)
    return float(np.percentile(d, 95)), math.degrees(float(np.median(tr.state[keep, 2])))


def test_weathervaning_holds_station_across_a_current_a_fixed_heading_cannot():
    cfg = load_controller("mu_asv_station")
    on_m, on_heading = _hold(cfg)
    off_m, _ = _hold(replace(cfg, station=replace(cfg.station, weathervane_time_constant_s=0.0)))
    assert on_m < 1.0, on_m                     # measured 0.55 m (1.2 m before the faster turn far off)
    assert off_m > 20.0, off_m                  # measured 56 m: swept away
    assert abs(on_heading + 90.0) < 20.0, on_heading   # bow west, into the current setting east


def _law(cfg, law: str):
    return replace(cfg, station=replace(cfg.station, weathervane_law=law))


def test_a_weak_current_across_the_hull_turns_the_bow_the_weather_law_never_did():
    """0.1 m/s on the beam, no wind: under 5 N across the bow, so the former law never turned and
    the boat sat 6-7 m down-current; the position law turns the bow into it and holds.  Below the
    weather's threshold the turn has its authority from the lateral error beyond 0.4 m
    (weathervane_error_dead_band_m), so the bow rests short of the current's bearing once the
    error is inside that (without it: 2.1 m, the drift while the bow turned the whole 90 deg)."""
    cfg = load_controller("mu_asv_station")
    weak = EnvironmentConfig(current_speed_m_s=0.1, current_to_deg=90.0)
    for seed in (1, 2):
        on_m, on_heading = _hold(cfg, weak, seed)
        old_m, old_heading = _hold(_law(cfg, "weather"), weak, seed)
        print(f"seed {seed}: position law p95 {on_m:.2f} m, bow {on_heading:.0f} deg; weather law {old_m:.2f} m, {old_heading:.0f} deg")
        assert on_m < 0.9, on_m                 # measured 0.45, 0.65 m (0.80, 0.80 before the filter's 0.2)
        assert old_m > 5.0, old_m               # measured 7.5, 6.9 m
        assert abs(on_heading + 90.0) < 20.0, on_heading   # measured -94, -83 deg


def test_in_calm_water_the_heading_stays():
    """The turn rate falls as (weather force / 5 N)^2: in calm water the lateral loop's correction
    is GPS noise, and integrated at full rate it walked the heading 50-180 deg round in 150 s."""
    cfg = load_controller("mu_asv_station")
    v = load_vehicle("mu_asv")
    for seed in (1, 2):
        tr = run_closed_loop(v, v, cfg, HOLD, EnvironmentConfig(), seed=seed, sensors=SensorNoise(),
                             link=LinkImpairment(delay_ticks=2, seed=seed))
        h = np.degrees((tr.state[tr.t > 30.0, 2] + math.pi) % (2 * math.pi) - math.pi)
        print(f"seed {seed}: heading {h.min():.1f} .. {h.max():.1f} deg")
        assert np.max(np.abs(h)) < 3.0          # measured within 0.6 and 2.5 deg


def test_the_campaigns_station_cases_stay_within_a_metre_where_the_weather_law_drifted_metres():
    """The first 8 station cases of `sitl evaluate --campaign` (seed 1: wind to 12 m/s, currents to
    0.4 m/s from any side, plant mismatch, GPS noise x1-2, 120 ms delay).  The 0.5 m target is
    still missed in most (the 2 s drive's position loops are soft), but the drift is gone:
    p95 0.46-1.07 m, median 0.55 m (0.51-1.06 m, median 0.78 m with the filter's default process
    noise and without the faster turn far off; 0.50-1.13 m, median 0.93 m without the error dead
    band and the heading feed-forward either), where the weather law left 2.5-8.1 m (median 4.9 m)."""
    from sitl import campaign
    cases = [c for c in campaign.draw_cases("mu_asv", 24, seed=1) if c.task == "station"][:8]
    p95 = sorted(campaign.run_case(c)["metrics"]["p95_m"] for c in cases)
    print("station p95 m:", [round(x, 2) for x in p95])
    assert p95[-1] < 1.2 and p95[3] < 0.6 and p95[0] < 0.5


def test_a_current_under_the_weather_threshold_no_longer_drifts_the_boat_metres(monkeypatch):
    """Campaign cases 168 (0.03 m/s across the bow in 0.8 m/s wind) and 186 (dead calm, 0.03 m/s):
    under 5 N of weather the turn had (F / 5 N)^2 of its rate and the boat drifted 3.4 and 2.2 m
    (p95 after 60 s); a lateral error beyond 0.4 m now gives it authority."""
    from sitl import campaign
    cases = {c.index: c for c in campaign.draw_cases("mu_asv", 187, seed=1)}
    p95 = {i: campaign.run_case(cases[i])["metrics"]["p95_m"] for i in (168, 186)}
    print("p95 m:", p95)
    assert p95[168] < 0.9 and p95[186] < 0.9, p95       # measured 0.71, 0.50 m
    cfg = load_controller("mu_asv_station")
    without = replace(cfg, station=replace(cfg.station, weathervane_error_dead_band_m=0.0))
    monkeypatch.setattr(campaign, "load_controller", lambda name: without)
    assert campaign.run_case(cases[168])["metrics"]["p95_m"] > 2.5        # measured 2.7 m (3.4 before the filter's 0.2)


def test_a_strong_current_across_the_bow_turns_it_in_seconds_not_a_minute(monkeypatch):
    """Campaign case 105: 0.5 m/s of current 88 deg off the bow in 1.1 m/s wind.  At 1 / 20 s the
    turn to face it (90 deg) took most of a minute, the current swept the boat 7.4 m off and the
    judged minute still held its return; far off the turn now runs up to (1 + angle / 60 deg)
    times faster (weathervane_fast_angle_deg)."""
    from sitl import campaign
    from sitl.closed_loop import run_closed_loop
    case = {c.index: c for c in campaign.draw_cases("mu_asv", 106, seed=1)}[105]
    traces = []      # each run's trace, as the campaign's judge saw it
    real_run = run_closed_loop

    def kept(*a, **kw):
        traces.append(real_run(*a, **kw))
        return traces[-1]

    monkeypatch.setattr(campaign, "run_closed_loop", kept)
    cfg = load_controller("mu_asv_station")
    figures = {}     # fast angle -> (p95 after 60 s, worst distance) m
    for fast in (cfg.station.weathervane_fast_angle_deg, 0.0):
        monkeypatch.setattr(campaign, "load_controller",
                            lambda name, f=fast: replace(cfg, station=replace(cfg.station, weathervane_fast_angle_deg=f)))
        p95 = campaign.run_case(case)["metrics"]["p95_m"]
        tr, sp = traces[-1], traces[-1].setpoints[0]
        figures[fast] = (p95, float(np.max(np.hypot(tr.state[:, 0] - sp.hold_north_m, tr.state[:, 1] - sp.hold_east_m))))
    print("fast turn (p95, worst) m:", figures)
    fast_p95, fast_worst = figures[cfg.station.weathervane_fast_angle_deg]
    slow_p95, slow_worst = figures[0.0]
    assert fast_worst < 5.0 and slow_worst > 6.0, (fast_worst, slow_worst)   # measured 4.5, 7.4 m
    assert fast_p95 < 1.0 and slow_p95 > 1.5, (fast_p95, slow_p95)           # measured 0.87, 2.2 m
