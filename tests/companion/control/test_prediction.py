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
    assert cfg.roll_rate.prediction_s == pytest.approx(0.14)
    mean, peak = _mean_roll_rate_deg_s(cfg, 3)
    assert mean == pytest.approx(10.0, rel=0.10) and peak < 15.0, (mean, peak)    # 10.9, 11.3 deg/s
    blind = replace(cfg, roll_rate=replace(cfg.roll_rate, prediction_s=0.0))
    mean_blind, peak_blind = _mean_roll_rate_deg_s(blind, 3)
    assert peak_blind > 40.0, (mean_blind, peak_blind)   # it falls over and over: -2.5 mean, 148 deg/s peaks
