"""The Smith predictor of the dob rate loops (``prediction_s``): the AUV rolling through at
10 deg/s behind 60 ms of delay each way (lockstep, seeded)."""
from dataclasses import replace

import numpy as np
import pytest

from companion.config.controller import load_controller
from companion.config.mission import parse_mission
from companion.config.vehicle import load_vehicle
from sitl.closed_loop import LinkImpairment, SensorNoise, run_closed_loop
from sitl.environment import EnvironmentConfig

ROLL = parse_mission({"name": "roll", "steps": [{"name": "roll", "duration_s": 60, "surge_m_s": 1.5,
                                                  "roll_rate_deg_s": 10}]}, "test")


def _mean_roll_rate_deg_s(cfg, delay_ticks):
    v = load_vehicle("auv_2dof")
    tr = run_closed_loop(v, v, cfg, ROLL, EnvironmentConfig(), seed=3, initial_state=[0, 0, 0, 0, 1.5, 0, 0, 0],
                         sensors=SensorNoise(), link=LinkImpairment(delay_ticks=delay_ticks, seed=3))
    tail = tr.t - tr.t[0] >= 45.0
    return float(np.degrees(np.mean(tr.state[tail, 7]))), float(np.degrees(np.max(np.abs(tr.state[tail, 7]))))


def test_the_predictor_rolls_through_behind_the_delay_where_the_same_law_without_it_cannot():
    cfg = load_controller("auv_surge_roll_robust")
    assert cfg.roll_rate.prediction_s == pytest.approx(0.12)     # 3 ticks each way
    mean, peak = _mean_roll_rate_deg_s(cfg, 3)
    # 10.02, 10.03 deg/s: even through the revolution (10.9 and 11.3 before the fins' lag was
    # modelled and the model taken at the end of each predicted tick)
    assert mean == pytest.approx(10.0, rel=0.01) and peak < 10.3, (mean, peak)
    blind = replace(cfg, roll_rate=replace(cfg.roll_rate, prediction_s=0.0))
    mean_blind, peak_blind = _mean_roll_rate_deg_s(blind, 3)
    assert peak_blind > 40.0, (mean_blind, peak_blind)   # it falls over and over: 0.1 mean, 107 deg/s peaks


def test_the_inputs_in_flight_are_the_last_round_trip_of_applied_inputs():
    from types import SimpleNamespace

    from companion.profiles import ControlInternal, _in_flight
    g = SimpleNamespace(law="dob", prediction_s=0.06)     # 3 ticks at 50 Hz
    internal, seen_log = ControlInternal(), []
    for applied in (1.0, 2.0, 3.0, 4.0, 5.0):
        store = {}
        pending, seen = _in_flight("yaw_rate", g, applied, internal, 0.02, store)
        internal = replace(internal, inputs=store)
        seen_log.append(seen)
    assert pending == (3.0, 4.0, 5.0)          # not in the measurement yet, oldest first
    assert seen_log == [1.0, 1.0, 1.0, 1.0, 2.0]   # what acted on the state the observer sees
    assert _in_flight("yaw_rate", SimpleNamespace(law="seed", prediction_s=0.06), 7.0, internal, 0.02, {}) == ((), 7.0)


def test_a_predictor_on_an_identified_vehicle_file_is_refused_in_one_line():
    from companion.config.identified import load_identified
    from companion.config.schema import ConfigError
    from companion.config.vehicle import vehicle_path
    from companion.pipeline import check_pairing
    cfg = load_controller("identified_surge_heading")
    cfg = replace(cfg, surge=replace(cfg.surge, prediction_s=0.1))
    with pytest.raises(ConfigError, match="surge.prediction_s"):
        check_pairing(load_identified(vehicle_path("mu_asv_identified")), cfg)
