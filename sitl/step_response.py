"""Open-loop step tests on the simulated plant, identified like seed 002 (eqs. (7)-(8)).

Input gain g (seed 002's "PWM (0-255) parameter" / 256) maps to PWM 1500 + 400 g us on the
main thrusters (surge test) and 1500 +/- 400 g us on the bow thruster (starboard/port yaw
tests).  Distances are identified in mm (E in mm/s, as Table 2), yaw rates in rad/s (E in
rad/s, Tables 3-4).  All gains of one test run as one batch.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from companion.config.vehicle import Vehicle
from companion.frames import NORTH, EAST, YAW_RATE
from companion.identification import FirstOrderFit, fit_distance, fit_rate
from companion.thruster_data import PWM_HALF_RANGE_US, PWM_NEUTRAL_US
from sitl.vessel import VesselBatch

SEED_002_GAINS = (42 / 256, 85 / 256, 128 / 256)
# seed 002 Tables 2-4: (E / input gain average, tau average)
SEED_002_TABLES = {
    "surge": {"e_per_gain": 1928.0, "tau_s": 10.28, "e_unit": "mm/s"},
    "yaw_starboard": {"e_per_gain": 3.99, "tau_s": 1.56, "e_unit": "rad/s"},
    "yaw_port": {"e_per_gain": 3.33, "tau_s": 1.70, "e_unit": "rad/s"},
}


@dataclass(frozen=True)
class StepFit:
    test: str
    input_gain: float
    fit: FirstOrderFit

    @property
    def e_per_gain(self) -> float:
        return self.fit.gain_e / self.input_gain


def _run(vehicle: Vehicle, pwm: np.ndarray, duration_s: float, sample_every: int):
    batch = VesselBatch(vehicle, n=pwm.shape[0])
    t, dist, rate = [], [], []
    for i in range(int(round(duration_s / batch.dt_s))):
        x = batch.step(pwm)
        if (i + 1) % sample_every == 0:
            t.append(batch.time_s)
            dist.append(np.hypot(x[NORTH], x[EAST]) * 1000.0)
            rate.append(x[YAW_RATE].copy())
    return np.asarray(t), np.asarray(dist), np.asarray(rate)


def step_tests(vehicle: Vehicle, gains=SEED_002_GAINS, main=("main_port", "main_starboard"), bow="bow",
               surge_duration_s: float = 80.0, yaw_duration_s: float = 20.0) -> list[StepFit]:
    n_act = len(vehicle.actuators)
    main_idx = [vehicle.actuator_index(m) for m in main]
    bow_idx = vehicle.actuator_index(bow)
    fits = []
    pwm = np.full((len(gains), n_act), PWM_NEUTRAL_US)
    for j, g in enumerate(gains):
        pwm[j, main_idx] = PWM_NEUTRAL_US + PWM_HALF_RANGE_US * g
    t, dist, _ = _run(vehicle, pwm, surge_duration_s, 10)
    fits += [StepFit("surge", g, fit_distance(t, dist[:, j])) for j, g in enumerate(gains)]
    for test, sign in (("yaw_starboard", 1.0), ("yaw_port", -1.0)):
        pwm = np.full((len(gains), n_act), PWM_NEUTRAL_US)
        for j, g in enumerate(gains):
            pwm[j, bow_idx] = PWM_NEUTRAL_US + sign * PWM_HALF_RANGE_US * g
        t, _, rate = _run(vehicle, pwm, yaw_duration_s, 5)
        fits += [StepFit(test, g, fit_rate(t, sign * rate[:, j])) for j, g in enumerate(gains)]
    return fits


def summarize(fits: list[StepFit]) -> dict[str, dict[str, float]]:
    """Per test: averages of E / input gain and tau over the gains, beside the paper's."""
    out = {}
    for test, paper in SEED_002_TABLES.items():
        sel = [f for f in fits if f.test == test]
        e = float(np.mean([f.e_per_gain for f in sel]))
        tau = float(np.mean([f.fit.time_constant_s for f in sel]))
        out[test] = {"e_per_gain": e, "tau_s": tau, "paper_e_per_gain": paper["e_per_gain"],
                     "paper_tau_s": paper["tau_s"], "e_unit": paper["e_unit"],
                     "e_error_pct": 100.0 * (e / paper["e_per_gain"] - 1.0),
                     "tau_error_pct": 100.0 * (tau / paper["tau_s"] - 1.0)}
    return out
