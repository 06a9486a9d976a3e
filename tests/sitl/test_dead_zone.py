"""The thruster dead zone's demand filter (``station.thruster_dead_zone_demand_s``) in closed loop:
the mu_asv at 1 m/s with a light wind on the beam and an attitude without noise (as the real
firmware's EKF gives it in calm water), lockstep and seeded.  The wind's small steady yaw
moment needs less than the 2 % dead zone of the bow; dropped, the heading sits off by the zone's
width and the bow pulses across its edge."""
from dataclasses import replace

import numpy as np
import pytest

from companion.config.controller import load_controller
from companion.config.mission import parse_mission
from companion.config.vehicle import load_vehicle
from sitl.closed_loop import LinkImpairment, SensorNoise, run_closed_loop
from sitl.environment import EnvironmentConfig

RUN = parse_mission({"name": "run", "steps": [{"name": "run", "duration_s": 60, "surge_m_s": 1.0,
                                                "heading_deg": 0}]}, "test")


def _bow_and_heading(demand_s: float) -> tuple[float, float]:
    """(bow starts per second, heading p95 deg) over the last 30 s."""
    cfg = load_controller("mu_asv_station")
    cfg = replace(cfg, station=replace(cfg.station, thruster_dead_zone_demand_s=demand_s))
    v = load_vehicle("mu_asv")
    tr = run_closed_loop(v, v, cfg, RUN, EnvironmentConfig(wind_speed_m_s=2.0, wind_from_deg=90.0), seed=1,
                         initial_state=[0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0],
                         sensors=SensorNoise(heading_noise_deg=0.0, yaw_rate_noise_deg_s=0.0),
                         link=LinkImpairment(delay_ticks=2, seed=1))
    tail = tr.t >= 30.0
    on = np.abs(tr.pwm[tail, 2] - 1500.0) >= 1.0
    starts_per_s = float(np.sum(on[1:] & ~on[:-1])) / (np.sum(tail) / 50.0)
    return starts_per_s, float(np.percentile(np.abs(np.degrees(tr.state[tail, 2])), 95))


def test_the_shipped_mu_asv_file_gives_a_steady_small_need_and_does_not_pulse_the_bow():
    assert load_controller("mu_asv_station").station.thruster_dead_zone_demand_s == pytest.approx(0.3)
    starts, heading = _bow_and_heading(0.3)
    dropped_starts, dropped_heading = _bow_and_heading(0.0)
    # measured: 1.8 starts a second, p95 0.22 deg, against 13.4 and 0.68 deg
    assert starts < 3.0 and heading < 0.35, (starts, heading)
    assert dropped_starts > 10.0 and dropped_heading > 0.55, (dropped_starts, dropped_heading)
