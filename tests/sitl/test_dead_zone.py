"""The thruster dead zone in closed loop, lockstep and seeded.

Its demand filter (``station.thruster_dead_zone_demand_s``): the mu_asv at 1 m/s with a light wind
on the beam and an attitude without noise (as the real firmware's EKF gives it in calm water).
The wind's small steady yaw moment needs less than the 2 % dead zone of the bow; dropped, the
heading sits off by the zone's width and the bow pulses across its edge.

Its start wait (``station.thruster_dead_zone_start_s``): holding station in the demo's sea with the
sensors' noise, the noise lifts the led bow's command past the zone for a tick or two at a time."""
import math
from dataclasses import replace

import numpy as np
import pytest

from companion.config.controller import load_controller
from companion.config.mission import parse_mission
from companion.config.vehicle import load_vehicle
from companion.metrics import hold_metrics
from sitl.closed_loop import LinkImpairment, SensorNoise, run_closed_loop
from sitl.environment import EnvironmentConfig

RUN = parse_mission({"name": "run", "steps": [{"name": "run", "duration_s": 60, "surge_m_s": 1.0,
                                                "heading_deg": 0}]}, "test")


def _mu_asv_station(**station):
    cfg = load_controller("mu_asv_station")
    return replace(cfg, station=replace(cfg.station, **station))


def _starts_per_s(bow_pwm_us: np.ndarray, rate_hz: float = 50.0) -> float:
    on = np.abs(bow_pwm_us - 1500.0) >= 1.0
    return float(np.sum(on[1:] & ~on[:-1])) / (len(on) / rate_hz)


def _bow_and_heading(demand_s: float) -> tuple[float, float]:
    """(bow starts per second, heading p95 deg) over the last 30 s."""
    cfg = _mu_asv_station(thruster_dead_zone_demand_s=demand_s)
    v = load_vehicle("mu_asv")
    tr = run_closed_loop(v, v, cfg, RUN, EnvironmentConfig(wind_speed_m_s=2.0, wind_from_deg=90.0), seed=1,
                         initial_state=[0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0],
                         sensors=SensorNoise(heading_noise_deg=0.0, yaw_rate_noise_deg_s=0.0),
                         link=LinkImpairment(delay_ticks=2, seed=1))
    tail = tr.t >= 30.0
    return _starts_per_s(tr.pwm[tail, 2]), float(np.percentile(np.abs(np.degrees(tr.state[tail, 2])), 95))


def test_the_shipped_mu_asv_file_gives_a_steady_small_need_and_does_not_pulse_the_bow():
    assert load_controller("mu_asv_station").station.thruster_dead_zone_demand_s == pytest.approx(0.3)
    starts, heading = _bow_and_heading(0.3)
    dropped_starts, dropped_heading = _bow_and_heading(0.0)
    # measured: 1.5 starts a second, p95 0.24 deg, against 8.7 and 0.71 deg (13.4 before the start
    # wait below: the dropped need still reaches the zone's edge and pulses across it)
    assert starts < 3.0 and heading < 0.35, (starts, heading)
    assert dropped_starts > 6.0 and dropped_heading > 0.55, (dropped_starts, dropped_heading)


HOLD = parse_mission({"name": "hold", "steps": [{"name": "hold", "duration_s": 90, "hold": "here",
                                                  "heading_deg": 0}]}, "test")


def _holding(start_s: float, seed: int) -> tuple[float, float, float]:
    """(bow starts per second, bow's mean |PWM change| per tick us, hold p95 m) over the last minute
    of a 90 s hold at rest in the demo test's sea (5 m/s, Hs 0.2 m) with the sensors' noise."""
    v = load_vehicle("mu_asv")
    tr = run_closed_loop(v, v, _mu_asv_station(thruster_dead_zone_start_s=start_s), HOLD,
                         EnvironmentConfig(wind_speed_m_s=5.0, wave_hs_m=0.2), seed=seed, sensors=SensorNoise(),
                         link=LinkImpairment(delay_ticks=2, seed=seed))
    tail = tr.t >= 30.0
    sp, x = tr.setpoints[-1], tr.state[tail]
    hm = hold_metrics(x[:, 0] - sp.hold_north_m, x[:, 1] - sp.hold_east_m,
                      (x[:, 2] + math.pi) % (2 * math.pi) - math.pi)
    bow = tr.pwm[tail, 2]
    return _starts_per_s(bow), float(np.mean(np.abs(np.diff(bow)))), hm["p95_distance_m"]


@pytest.mark.parametrize("seed", [1, 2])
def test_the_bow_does_not_start_on_the_noise_holding_station_and_holds_as_well(seed):
    assert load_controller("mu_asv_station").station.thruster_dead_zone_start_s == pytest.approx(0.06)
    starts, change_us, p95_m = _holding(0.06, seed)
    at_once_starts, at_once_change_us, at_once_p95_m = _holding(0.0, seed)
    # measured (seeds 1 / 2): 2.6 / 2.6 starts a second and 6.4 / 8.9 us a tick, against 6.0 / 4.8 and
    # 12.9 / 13.1 us starting at once; hold p95 0.309 / 0.309 m, against 0.307 / 0.310 m
    assert starts < 3.0 and at_once_starts > 4.5, (starts, at_once_starts)
    assert change_us < 0.7 * at_once_change_us, (change_us, at_once_change_us)
    assert p95_m <= 0.35 and abs(p95_m - at_once_p95_m) < 0.01, (p95_m, at_once_p95_m)
