"""Lockstep closed loop in one process: the companion's pure pipeline on the simulated plant.

No sockets and no clocks: each control tick the plant advances by its own fixed steps, the
companion sees the true state as its navigation estimate (estimation is tested apart), and
its PWM goes straight to the plant's actuators.  For controller evaluation and tuning.
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from companion.allocation import ForceAllocator, PatternAllocator
from companion.config.controller import Controller
from companion.config.identified import IdentifiedVehicle
from companion.config.mission import Mission
from companion.config.vehicle import Vehicle
from companion.estimation import NavEstimate
from companion.frames import (EAST, HEADING, NORTH, ROLL, ROLL_RATE, SURGE, SWAY, YAW_RATE, body_to_ned)
from companion.guidance import MissionProgress, mission_setpoint
from companion.profiles import ControlInternal, control
from companion.vehicle_model import FirstOrderModel, PhysicalModel
from sitl.environment import EnvironmentConfig
from sitl.vessel import Vessel


def truth_estimate(x) -> NavEstimate:
    vn, ve = body_to_ned(x[SURGE], x[SWAY], x[HEADING])
    return NavEstimate(origin=(0.0, 0.0), x=(x[NORTH], x[EAST], vn, ve), roll_rad=x[ROLL], heading_rad=x[HEADING],
                       roll_rate_rad_s=x[ROLL_RATE], yaw_rate_rad_s=x[YAW_RATE], position_stamp_s=0.0,
                       attitude_stamp_s=0.0, gps_fix_type=3)


@dataclass
class Trace:
    t: np.ndarray
    state: np.ndarray          # (n, 8)
    pwm: np.ndarray            # (n, n_actuators)
    setpoints: list
    diagnostics: list


class Pipeline:
    """The companion's estimation-free chain: guidance -> control -> allocation."""

    def __init__(self, model_vehicle: Vehicle | IdentifiedVehicle, controller: Controller, mission: Mission):
        self.cfg, self.mission = controller, mission
        if isinstance(model_vehicle, IdentifiedVehicle):
            self.model = FirstOrderModel(model_vehicle)
            self.allocator = PatternAllocator(model_vehicle)
        else:
            self.model = PhysicalModel.from_vehicle(model_vehicle)
            self.allocator = ForceAllocator(model_vehicle, controller.station.actuator_time_constant_s,
                                            controller.station.lateral_weight)
        self.reset()

    def reset(self) -> None:
        self.progress = MissionProgress()
        self.internal = ControlInternal()
        self.thrust_state = self.allocator.initial_state() if isinstance(self.allocator, ForceAllocator) else None

    def tick(self, nav: NavEstimate, now_s: float, dt: float):
        sp, self.progress = mission_setpoint(self.mission, self.progress, nav, now_s, self.cfg.guidance.lookahead_m,
                                             self.cfg.guidance.acceptance_radius_m)
        cmd, self.internal, diag = control(self.cfg.profile, self.model, self.cfg, nav, sp, self.internal, dt)
        if cmd.kind == "neutral":
            if self.thrust_state is not None:
                _, self.thrust_state = self.allocator.allocate((0, 0, 0, 0), ("X", "Y", "N", "K"), nav.surge_m_s,
                                                               self.thrust_state, dt)
            return sp, self.allocator.neutral(), diag
        if cmd.kind == "force":
            res, self.thrust_state = self.allocator.allocate(cmd.tau, cmd.dofs, nav.surge_m_s, self.thrust_state, dt)
        else:
            res = self.allocator.allocate(cmd.gains)
        self.internal = replace(self.internal, limits=res.limits)
        return sp, res.pwm_us, diag


def run_closed_loop(plant: Vehicle, model_vehicle, controller: Controller, mission: Mission,
                    environment: EnvironmentConfig | None = None, seed: int = 0,
                    initial_state=None) -> Trace:
    vessel = Vessel(plant, environment, seed=seed)
    vessel.reset(state=initial_state)
    pipe = Pipeline(model_vehicle, controller, mission)
    dt = 1.0 / controller.rate_hz
    substeps = max(1, int(round(dt / vessel.dt_s)))
    total = sum(s.duration_s for s in mission.steps)
    ts, xs, ps, sps, diags = [], [], [], [], []
    while vessel.time_s < total - 1e-9 and not pipe.progress.done:
        sp, pwm, diag = pipe.tick(truth_estimate(vessel.state), vessel.time_s, dt)
        for _ in range(substeps):
            vessel.step(pwm)
        ts.append(vessel.time_s)
        xs.append(list(vessel.state))
        ps.append(list(pwm))
        sps.append(sp)
        diags.append(diag)
    return Trace(np.array(ts), np.array(xs), np.array(ps), sps, diags)
