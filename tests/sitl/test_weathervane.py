"""Station keeping across a current (lockstep, seeded): the mu_asv's only lateral force is a bow
thruster that also yaws it, so held on a fixed heading it is swept away; weathervaning (the bow
along the force that cancels the observers' estimates) holds it."""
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


def _hold(cfg):
    v = load_vehicle("mu_asv")
    tr = run_closed_loop(v, v, cfg, HOLD, BEAM_CURRENT, seed=1, sensors=SensorNoise(),
                         link=LinkImpairment(delay_ticks=2, seed=1))
    sp, keep = tr.setpoints[0], tr.t > 60.0
    d = np.hypot(tr.state[keep, 0] - sp.hold_north_m, tr.state[keep, 1] - sp.hold_east_m)
    return float(np.percentile(d, 95)), math.degrees(float(np.median(tr.state[keep, 2])))


def test_weathervaning_holds_station_across_a_current_a_fixed_heading_cannot():
    cfg = load_controller("mu_asv_station")
    on_m, on_heading = _hold(cfg)
    off_m, _ = _hold(replace(cfg, station=replace(cfg.station, weathervane_time_constant_s=0.0)))
    assert on_m < 6.0, on_m                     # measured 4.3 m (the drift before the bow has turned)
    assert off_m > 20.0, off_m                  # measured 56 m: swept away
    assert abs(on_heading + 90.0) < 20.0, on_heading   # bow west, into the current setting east
