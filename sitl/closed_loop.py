"""Lockstep closed loop in one process: the companion's pure pipeline on the simulated plant.

No sockets and no clocks: each control tick the plant advances by its own fixed steps, the
companion sees the true state as its navigation estimate (estimation is tested apart), and
its PWM goes straight to the plant's actuators.  For controller evaluation and tuning.
"""
from __future__ import annotations

import collections
import math
from dataclasses import dataclass

import numpy as np

from companion.config.controller import Controller
from companion.config.mission import Mission
from companion.config.vehicle import Vehicle
from companion.estimation import NavEstimate
from companion.frames import (EAST, HEADING, NORTH, ROLL, ROLL_RATE, SURGE, SWAY, YAW_RATE, body_to_ned)
from companion.pipeline import Pipeline
from sitl.environment import EnvironmentConfig
from sitl.vessel import DEFAULT_DT_S, Vessel


DEFAULT_HOME = (35.0, 139.8)  # the SITL's default home; waypoints in lat/lon are taken about it


def truth_estimate(x, home=DEFAULT_HOME) -> NavEstimate:
    vn, ve = body_to_ned(x[SURGE], x[SWAY], x[HEADING])
    return NavEstimate(origin=home, x=(x[NORTH], x[EAST], vn, ve), roll_rad=x[ROLL], heading_rad=x[HEADING],
                       roll_rate_rad_s=x[ROLL_RATE], yaw_rate_rad_s=x[YAW_RATE], position_stamp_s=0.0,
                       attitude_stamp_s=0.0, gps_fix_type=3)


@dataclass(frozen=True)
class LinkImpairment:
    """A poor link between companion and autopilot, per control tick: telemetry and commands each
    delayed by ``delay_ticks`` and each lost with probability ``loss`` (a lost telemetry sample
    leaves the last one in use, a lost command the last applied), plus attitude sensor noise.
    Seeded: the same seed gives the same losses and noise."""
    delay_ticks: int = 0
    loss: float = 0.0
    heading_noise_deg: float = 0.0
    yaw_rate_noise_deg_s: float = 0.0
    seed: int = 0


@dataclass
class Trace:
    t: np.ndarray
    state: np.ndarray          # (n, 8)
    pwm: np.ndarray            # (n, n_actuators)
    setpoints: list
    diagnostics: list


def run_closed_loop(plant: Vehicle, model_vehicle, controller: Controller, mission: Mission,
                    environment: EnvironmentConfig | None = None, seed: int = 0,
                    initial_state=None, plant_dt_s: float = DEFAULT_DT_S, link: LinkImpairment | None = None) -> Trace:
    vessel = Vessel(plant, environment, dt_s=plant_dt_s, seed=seed)
    vessel.reset(state=initial_state)
    pipe = Pipeline(model_vehicle, controller, mission)
    dt = 1.0 / controller.rate_hz
    substeps = max(1, int(round(dt / vessel.dt_s)))
    total = sum(s.duration_s for s in mission.steps)
    link = link or LinkImpairment()
    rng = np.random.default_rng(link.seed)
    telemetry = collections.deque(maxlen=link.delay_ticks + 1)
    commands = collections.deque([pipe.neutral()] * (link.delay_ticks + 1), maxlen=link.delay_ticks + 1)
    seen, applied = None, pipe.neutral()
    ts, xs, ps, sps, diags = [], [], [], [], []
    while vessel.time_s < total - 1e-9 and not pipe.progress.done:
        measured = list(vessel.state)
        if link.heading_noise_deg or link.yaw_rate_noise_deg_s:
            measured[HEADING] += rng.normal(0.0, math.radians(link.heading_noise_deg))
            measured[YAW_RATE] += rng.normal(0.0, math.radians(link.yaw_rate_noise_deg_s))
        telemetry.append(measured)
        if seen is None or rng.random() >= link.loss:
            seen = telemetry[0]
        sp, pwm, diag = pipe.tick(truth_estimate(seen), vessel.time_s, dt)
        commands.append(pwm)
        if rng.random() >= link.loss:
            applied = commands[0]
        for _ in range(substeps):
            vessel.step(applied)
        ts.append(vessel.time_s)
        xs.append(list(vessel.state))
        ps.append(list(applied))
        sps.append(sp)
        diags.append(diag)
    return Trace(np.array(ts), np.array(xs), np.array(ps), sps, diags)
