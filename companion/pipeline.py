"""The companion's chain for one control tick: guidance -> control -> allocation.  Pure apart
from the state it carries between ticks (mission progress, controller integrals, the
allocator's thrust model); the runtime and the simulator's closed loop both drive it."""
from __future__ import annotations

from dataclasses import replace

from companion.allocation import ForceAllocator, PatternAllocator
from companion.config.controller import Controller
from companion.config.identified import IdentifiedVehicle
from companion.config.mission import Mission
from companion.config.schema import ConfigError
from companion.config.vehicle import Vehicle
from companion.estimation import NavEstimate
from companion.guidance import MissionProgress, mission_setpoint
from companion.profiles import ControlInternal, control
from companion.vehicle_model import FirstOrderModel, PhysicalModel


def check_pairing(model_vehicle: Vehicle | IdentifiedVehicle, controller: Controller) -> None:
    """Refuse, before anything is armed, a controller that cannot run on this vehicle file."""
    if controller.station.law == "seed002" and not isinstance(model_vehicle, IdentifiedVehicle):
        raise ConfigError(f"controller {controller.name}", "station.law",
                          f"seed002 runs on an identified first-order vehicle file (model: first_order); "
                          f"{model_vehicle.name} is a physical model: use position_smc")


class Pipeline:
    """The companion's estimation-free chain: guidance -> control -> allocation."""

    def __init__(self, model_vehicle: Vehicle | IdentifiedVehicle, controller: Controller, mission: Mission):
        check_pairing(model_vehicle, controller)
        self.cfg, self.mission = controller, mission
        if isinstance(model_vehicle, IdentifiedVehicle):
            self.model = FirstOrderModel(model_vehicle)
            self.allocator = PatternAllocator(model_vehicle)
        else:
            self.model = PhysicalModel.from_vehicle(model_vehicle)
            self.allocator = ForceAllocator(model_vehicle, controller.station.actuator_time_constant_s,
                                            controller.station.lateral_weight, controller.station.thruster_dead_zone)
        self.reset()

    def manual(self, cmd, nav: NavEstimate, dt: float) -> tuple[float, ...]:
        """The pilot's sticks through the same allocation and output path: full stick = the
        actuators' full authority in that DOF (physical), or input gain 1 (identified)."""
        if isinstance(self.allocator, PatternAllocator):
            gains = {"surge": cmd.surge}
            if self.allocator.vehicle.yaw is not None:
                gains["yaw"] = cmd.yaw
            return self.allocator.allocate(gains).pwm_us
        a = self.allocator.authority(nav.surge_m_s)
        tau = (cmd.surge * a[0], cmd.lateral * a[1], cmd.yaw * a[2], cmd.roll * a[3])
        res, self.thrust_state = self.allocator.allocate(tau, ("X", "Y", "N", "K"), nav.surge_m_s,
                                                         self.thrust_state, dt)
        return res.pwm_us

    def neutral(self) -> tuple[float, ...]:
        return self.allocator.neutral()

    def reset_controllers(self) -> None:
        """Start the loops afresh (integrals, limits) but keep the mission's progress."""
        self.internal = ControlInternal()

    def reset(self) -> None:
        self.progress = MissionProgress()
        self.internal = ControlInternal()
        self.thrust_state = self.allocator.initial_state() if isinstance(self.allocator, ForceAllocator) else None

    def tick(self, nav: NavEstimate, now_s: float, dt: float):
        """One tick: returns (set-point, PWM per actuator, diagnostics for the log)."""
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
        self.internal = replace(self.internal, limits=res.limits, applied=res.applied)
        return sp, res.pwm_us, diag
