"""The companion's chain for one control tick: guidance -> control -> allocation.  Pure apart
from the state it carries between ticks (mission progress, controller integrals, the
allocator's thrust model); the runtime and the simulator's closed loop both drive it."""
from __future__ import annotations

from companion.allocation import ForceAllocator, PatternAllocator
from companion.config.controller import Controller
from companion.config.identified import IdentifiedVehicle
from companion.config.mission import Mission
from companion.config.schema import ConfigError
from companion.config.vehicle import Vehicle
from companion.estimation import NavEstimate
from companion.frozen import evolve
from companion.guidance import MissionProgress, mission_setpoint
from companion.profiles import CommandKind, ControlInternal, control
from companion.vehicle_model import FirstOrderModel, PhysicalModel


def check_pairing(model_vehicle: Vehicle | IdentifiedVehicle, controller: Controller) -> None:
    """Refuse, before anything is armed, a controller that cannot run on this vehicle file."""
    if controller.station.law == "seed002" and not isinstance(model_vehicle, IdentifiedVehicle):
        raise ConfigError(f"controller {controller.name}", "station.law",
                          f"seed002 runs on an identified first-order vehicle file (model: first_order); "
                          f"{model_vehicle.name} is a physical model: use position_smc")
    if isinstance(model_vehicle, IdentifiedVehicle):
        for loop in ("surge", "yaw_rate", "roll_rate"):
            if getattr(controller, loop).prediction_s > 0.0:
                raise ConfigError(f"controller {controller.name}", f"{loop}.prediction_s",
                                  f"the predictor runs on a physical vehicle file's model; {model_vehicle.name} is "
                                  f"an identified first-order one: set it to 0")


# what each profile needs of the vehicle and what a mission step must give it
PROFILE_DOFS = {"surge-heading": ("surge", "yaw"), "surge-roll": ("surge", "roll"),
                "station-keeping": ("surge", "yaw"), "waypoints": ("surge", "yaw")}
PROFILE_CONTROLLERS = {"surge-heading": "touristant_surge_heading, identified_surge_heading",
                       "surge-roll": "auv_surge_roll, identified_surge_roll", "station-keeping": "mu_asv_station, mu_asv_ga1, mu_asv_tuned",
                       "waypoints": "a controller file with profile: waypoints"}


def vehicle_dofs(v: Vehicle | IdentifiedVehicle) -> tuple[str, ...]:
    if isinstance(v, IdentifiedVehicle):
        return ("surge",) + (("yaw",) if v.yaw is not None else ()) + (("roll",) if v.roll is not None else ())
    return v.dofs


def surge_range_m_s(v: Vehicle | IdentifiedVehicle) -> tuple[float, float]:
    """The steady surge speeds the vehicle can reach, astern and ahead, in calm water at full
    authority: identified E per unit gain, or where the vehicle file's surge damping balances
    the actuators' full thrust."""
    if isinstance(v, IdentifiedVehicle):
        return -v.surge.e_negative_per_gain, v.surge.e_positive_per_gain
    alloc = ForceAllocator(v)
    b = alloc.b_static[0]
    ahead = float(sum(max(bi * lo, bi * hi) for bi, lo, hi in zip(b, alloc.lo, alloc.hi)))
    astern = float(sum(min(bi * lo, bi * hi) for bi, lo, hi in zip(b, alloc.lo, alloc.hi)))
    model = PhysicalModel.from_vehicle(v)

    def balance(force: float, sign: float) -> float:
        f = lambda u: model.surge_terms(u, 0.0, 0.0) + force  # noqa: E731
        lo, hi = 0.0, 50.0 * sign
        if (f(hi) > 0) == (sign > 0):   # no damping to stop it: no bound from the model
            return hi
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            if (f(mid) > 0) == (sign > 0):
                lo = mid
            else:
                hi = mid
        return lo
    return (balance(astern, -1.0) if astern < 0 else 0.0), (balance(ahead, 1.0) if ahead > 0 else 0.0)


def _step_kind(s) -> str:
    if s.neutral == "yes":
        return "neutral"
    if s.waypoints:
        return "waypoints"
    if s.hold is not None or s.north_m is not None or s.east_m is not None or s.lat_deg is not None:
        return "station-keeping"
    if s.roll_rate_deg_s is not None:
        return "surge-roll"
    if s.surge_m_s is not None or s.heading_deg is not None:
        return "surge-heading"
    return "empty"


def check_files(model_vehicle: Vehicle | IdentifiedVehicle, controller: Controller, mission: Mission | None) -> None:
    """Refuse, before anything is opened, a vehicle, controller and mission that do not belong
    together: the profile's DOFs on the vehicle, each mission step's kind for the profile, and
    set-points the vehicle cannot reach.  One ``ConfigError`` naming the pair and the fix.
    ``mission`` None checks the vehicle and the controller only."""
    check_pairing(model_vehicle, controller)
    prof, dofs = controller.profile, vehicle_dofs(model_vehicle)
    missing = [d for d in PROFILE_DOFS[prof] if d not in dofs]
    if missing:
        fits = [p for p, need in PROFILE_DOFS.items() if all(d in dofs for d in need)]
        raise ConfigError(f"controller {controller.name}", "profile",
                          f"{prof} needs the {' and '.join(missing)} DOF, which vehicle {model_vehicle.name} does "
                          f"not have (its DOFs: {', '.join(dofs)}); use a controller with profile "
                          f"{' or '.join(fits)} (e.g. {PROFILE_CONTROLLERS[fits[0]] if fits else '-'})")
    if mission is None:
        return
    where = f"mission {mission.name}"
    for i, s in enumerate(mission.steps):
        kind = _step_kind(s)
        label = f"steps[{i}]" + (f" ({s.name})" if s.name else "")
        if kind == "empty":
            raise ConfigError(where, label, f"sets nothing for a {prof} controller; give "
                              + {"surge-heading": "surge_m_s and heading_deg", "surge-roll": "surge_m_s and "
                                 "roll_rate_deg_s", "station-keeping": "hold: here (or north_m/east_m) and "
                                 "heading_deg", "waypoints": "waypoints and speed_m_s"}[prof] + ", or neutral: yes")
        ok = kind == "neutral" or kind == prof or (prof == "station-keeping" and kind == "surge-heading")
        if prof == "waypoints" and kind == "surge-heading":
            ok = True
        if prof == "station-keeping" and kind == "waypoints":
            ok = True   # line of sight feeds the surge and heading loops; position is watched
        if prof == "surge-roll" and kind == "surge-heading" and s.heading_deg is None:
            ok = True   # surge alone, roll rate held at zero
        if not ok:
            raise ConfigError(where, label, f"is a {kind} step but controller {controller.name} is {prof}: it would "
                              f"not do what the step asks; use a {kind} controller "
                              f"({PROFILE_CONTROLLERS[kind]}) or a mission written for {prof}")
    lo, hi = surge_range_m_s(model_vehicle)
    for i, s in enumerate(mission.steps):
        for key in ("surge_m_s", "speed_m_s"):
            value = getattr(s, key)
            if value is not None and not lo - 1e-9 <= value <= hi + 1e-9:
                raise ConfigError(where, f"steps[{i}].{key}",
                                  f"{value:g} m/s is beyond what vehicle {model_vehicle.name} can reach; allowed "
                                  f"{_floor2(lo):g} .. {_floor2(hi):g} m/s (steady speed at full thrust, "
                                  f"{'its identified E' if isinstance(model_vehicle, IdentifiedVehicle) else 'from its vehicle file'})")


def _floor2(x: float) -> float:
    import math
    return math.copysign(math.floor(abs(x) * 100.0) / 100.0, x)


class Pipeline:
    """The companion's estimation-free chain: guidance -> control -> allocation."""

    monitored = True    # the runtime's control monitor (companion/monitor.py) watches what it does

    def __init__(self, model_vehicle: Vehicle | IdentifiedVehicle, controller: Controller, mission: Mission):
        check_pairing(model_vehicle, controller)
        self.cfg, self.mission = controller, mission
        if isinstance(model_vehicle, IdentifiedVehicle):
            self.model = FirstOrderModel(model_vehicle)
            self.allocator = PatternAllocator(model_vehicle)
        else:
            self.model = PhysicalModel.from_vehicle(model_vehicle)
            st = controller.station
            self.allocator = ForceAllocator(model_vehicle, response_time_s=st.actuator_time_constant_s,
                                            sway_weight=st.lateral_weight, dead_zone=st.thruster_dead_zone,
                                            rudder_min_speed_m_s=st.rudder_min_speed_m_s,
                                            fast_response_time_s=st.fast_response_time_s,
                                            steering_priority=st.steering_priority,
                                            fin_response_time_s=st.fin_response_time_s,
                                            dead_zone_demand_s=st.thruster_dead_zone_demand_s,
                                            dead_zone_start_s=st.thruster_dead_zone_start_s)
        self.guide = None   # set-points from the ground station (runtime.operator's PlanGuide) when active
        self.reset()

    def manual(self, cmd, nav: NavEstimate, dt: float) -> tuple[float, ...]:
        """The pilot's sticks through the same allocation and output path: full stick = the
        actuators' full authority in that DOF (physical), or input gain 1 (identified)."""
        if isinstance(self.allocator, PatternAllocator):
            gains = {"surge": cmd.surge}
            if self.allocator.vehicle.yaw is not None:
                gains["yaw"] = cmd.yaw
            if self.allocator.vehicle.roll is not None:
                gains["roll"] = cmd.roll
            return self.allocator.allocate(gains).pwm_us
        a = self.allocator.authority(nav.surge_m_s)
        tau = (cmd.surge * a[0], cmd.lateral * a[1], cmd.yaw * a[2], cmd.roll * a[3])
        res, self.actuator_state = self.allocator.allocate(tau, ("X", "Y", "N", "K"), nav.surge_m_s,
                                                           self.actuator_state, dt)
        return res.pwm_us

    def turn_into_weather(self, step_index: int, heading_rad: float) -> None:
        """Hold this heading instead of the step's while the step lasts (the monitor's into_wind)."""
        self.heading_override = (step_index, heading_rad)

    def neutral(self) -> tuple[float, ...]:
        return self.allocator.neutral()

    def reset_controllers(self) -> None:
        """Start the loops afresh (integrals, limits) but keep the mission's progress."""
        self.internal = ControlInternal()

    def reset(self) -> None:
        self.heading_override: tuple[int, float] | None = None   # (step index, heading): monitor's into_wind
        self.progress = MissionProgress()
        self.internal = ControlInternal()
        self.actuator_state = self.allocator.initial_state() if isinstance(self.allocator, ForceAllocator) else None

    def tick(self, nav: NavEstimate, now_s: float, dt: float):
        """One tick: returns (set-point, PWM per actuator, diagnostics for the log)."""
        if self.guide is not None and self.guide.active:   # the autopilot's mission, go-to, hold
            sp = self.guide.setpoint(nav, now_s, self.cfg.guidance)
        else:
            sp, self.progress = mission_setpoint(self.mission, self.progress, nav, now_s, self.cfg.guidance)
        if self.heading_override is not None:
            step, heading = self.heading_override
            if step == sp.step_index and sp.hold_north_m is not None:
                sp = evolve(sp, heading_rad=heading)
            elif step != sp.step_index:
                self.heading_override = None
        cmd, self.internal, diag = control(self.cfg.profile, self.model, self.cfg, nav, sp, self.internal, dt)
        if cmd.kind is CommandKind.NEUTRAL:
            if self.actuator_state is not None:
                _, self.actuator_state = self.allocator.allocate((0, 0, 0, 0), ("X", "Y", "N", "K"),
                                                                 nav.surge_m_s, self.actuator_state, dt)
            return sp, self.allocator.neutral(), diag
        if cmd.kind is CommandKind.FORCE:
            res, self.actuator_state = self.allocator.allocate(cmd.tau, cmd.dofs, nav.surge_m_s, self.actuator_state,
                                                               dt)
        else:
            res = self.allocator.allocate(cmd.gains)
        self.internal = evolve(self.internal, limits=res.limits, applied=res.applied)
        return sp, res.pwm_us, diag
