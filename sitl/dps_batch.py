"""Seed 002's simple DPS on N gain sets at once: the scenario ``sitl tune`` optimises and
``sitl evaluate`` reports GA1/GA2 on.

The plant is the physical mu_asv (``VesselBatch``: T200 curves and lags, wind, gusts and
waves); the controller is the companion's own pure law (``companion.control.seed002``) on
the identified first-order vehicle file and its PWM patterns, so what is tuned here is what
``companion run`` executes.  Every candidate sees the same sea (same seed): the objectives
differ only by the gains.  Control at 50 Hz with one RK4 plant step per tick (0.02 s): the
batch budget (200 candidates x 60 s in 2 s) does not allow 0.01 s; the distance objective
moves by under 3 % between the two, the heading objective by 5-10 %, no more than gain
changes of 1e-6 move it (tests/sitl/test_dps_batch.py).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from companion.allocation import PatternAllocator
from companion.config.controller import Seed002Dps
from companion.config.identified import IdentifiedVehicle
from companion.config.mission import Mission, parse_mission
from companion.config.vehicle import Vehicle
from companion.control.seed002 import distance_smc, heading_smc
from companion.frames import EAST, HEADING, NORTH, SURGE, YAW_RATE, wrap_pi
from companion.thruster_data import PWM_MAX_US, PWM_MIN_US, PWM_NEUTRAL_US
from sitl.environment import EnvironmentConfig
from sitl.vessel import VesselBatch

GAIN_NAMES = ("k1", "alpha1_mm_s", "s11_s", "s12_s2", "k2", "alpha2_rad_s", "s21_per_s")
OBJECTIVES = ("rms_distance_m", "rms_heading_deg", "chatter_us")


@dataclass(frozen=True)
class DpsScenario:
    """Hold a point and a heading into the weather, starting off the point and off the heading."""
    duration_s: float = 60.0
    rate_hz: float = 50.0
    plant_dt_s: float = 0.02
    environment: EnvironmentConfig = field(default_factory=lambda: EnvironmentConfig(
        wind_speed_m_s=10.0, gust_std_m_s=1.0, wave_hs_m=0.3))
    seed: int = 1
    start_north_m: float = -3.0
    start_east_m: float = 0.0
    start_heading_deg: float = 15.0
    hold_heading_deg: float = 0.0     # the wind comes from north: bow into the weather

    def initial_state(self) -> list[float]:
        x = [0.0] * 8
        x[NORTH], x[EAST], x[HEADING] = self.start_north_m, self.start_east_m, math.radians(self.start_heading_deg)
        return x

    def mission(self) -> Mission:
        """The same hold as a companion mission, for running the scenario through the pipeline."""
        return parse_mission({"name": "dps scenario", "steps": [{"duration_s": self.duration_s, "north_m": 0.0,
                                                                 "east_m": 0.0, "heading_deg": self.hold_heading_deg}]},
                             "<DpsScenario>")

    def describe(self) -> str:
        e = self.environment
        return (f"hold (0, 0) heading {self.hold_heading_deg:g} deg for {self.duration_s:g} s from "
                f"({self.start_north_m:g}, {self.start_east_m:g}) m, {self.start_heading_deg:g} deg; wind "
                f"{e.wind_speed_m_s:g} m/s from {e.wind_from_deg:g} deg (gusts {e.gust_std_m_s:g} m/s), "
                f"Hs {e.wave_hs_m:g} m, seed {self.seed}; control {self.rate_hz:g} Hz")


@dataclass
class DpsResult:
    objectives: dict[str, np.ndarray]     # OBJECTIVES, one value per candidate
    t: np.ndarray | None = None           # (ticks,), when traces were asked for
    state: np.ndarray | None = None       # (ticks, 8, N)
    pwm: np.ndarray | None = None         # (ticks, N, n_actuators)
    sigma1: np.ndarray | None = None      # (ticks, N) distance surface, mm s, at each tick's start
    sigma2: np.ndarray | None = None      # (ticks, N) heading surface, rad/s


def gains_array(sets: list[Seed002Dps]) -> dict[str, np.ndarray]:
    return {k: np.array([getattr(s, k) for s in sets], float) for k in GAIN_NAMES}


def run_dps_batch(plant: Vehicle, model: IdentifiedVehicle, gains: dict[str, np.ndarray],
                  scenario: DpsScenario = DpsScenario(), traces: bool = False) -> DpsResult:
    n = len(gains["k1"])
    sc = scenario
    batch = VesselBatch(plant, n=n, environments=sc.environment, dt_s=sc.plant_dt_s, seeds=sc.seed)
    batch.reset(states=np.repeat(np.array(sc.initial_state())[:, None], n, axis=1))
    alloc = PatternAllocator(model)
    surge, has_yaw = model.surge, model.yaw is not None
    dt = 1.0 / sc.rate_hz
    substeps = max(1, int(round(dt / sc.plant_dt_s)))
    ticks = int(round(sc.duration_s * sc.rate_hz))
    hold_heading = math.radians(sc.hold_heading_deg)
    integral = np.zeros(n)
    sum_d2 = np.zeros(n)
    sum_h2 = np.zeros(n)
    sum_dpwm = np.zeros(n)
    prev_pwm = np.full((n, len(alloc.names)), PWM_NEUTRAL_US)
    ts, xs, ps, s1s, s2s = [], [], [], [], []
    for k in range(ticks):
        x = batch.state
        psi = x[HEADING]
        c, s = np.cos(psi), np.sin(psi)
        e_x = c * x[NORTH] + s * x[EAST]            # along-hull offset from the point (hold at 0, 0)
        u1, integral, sigma1 = distance_smc(e_x, x[SURGE], integral, surge.e_positive_per_gain, surge.tau_positive_s,
                                       surge.e_negative_per_gain, surge.tau_negative_s, gains["k1"],
                                       gains["alpha1_mm_s"], gains["s11_s"], gains["s12_s2"], dt)
        cmd = {"surge": u1}
        sigma2 = np.zeros(n)
        if has_yaw:
            cmd["yaw"], sigma2 = heading_smc(psi - hold_heading, x[YAW_RATE], gains["k2"], gains["alpha2_rad_s"],
                                        gains["s21_per_s"])
        pwm = np.clip(PWM_NEUTRAL_US + alloc.offsets_us(cmd), PWM_MIN_US, PWM_MAX_US)
        for _ in range(substeps):
            batch.step(pwm)
        x = batch.state
        sum_d2 += x[NORTH] ** 2 + x[EAST] ** 2
        sum_h2 += wrap_pi(x[HEADING] - hold_heading) ** 2
        if k > 0:
            sum_dpwm += np.mean(np.abs(pwm - prev_pwm), axis=1)
        prev_pwm = pwm
        if traces:
            s1s.append(sigma1)
            s2s.append(sigma2)
            ts.append(batch.time_s)
            xs.append(x.copy())
            ps.append(pwm.copy())
    bad = ~np.all(np.isfinite(batch.state), axis=0)
    objectives = {"rms_distance_m": np.sqrt(sum_d2 / ticks), "rms_heading_deg": np.degrees(np.sqrt(sum_h2 / ticks)),
                  "chatter_us": sum_dpwm / max(1, ticks - 1)}
    for v in objectives.values():
        v[bad | ~np.isfinite(v)] = 1e6        # a diverged candidate is dominated by everything
    if not traces:
        return DpsResult(objectives)
    return DpsResult(objectives, np.array(ts), np.array(xs), np.array(ps), np.array(s1s), np.array(s2s))
