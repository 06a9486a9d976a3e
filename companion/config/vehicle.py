"""Vehicle parameter files (``params/vehicles/*.yaml``): schema and loader.

Hydrodynamic derivatives follow SNAME/Fossen naming, with the unit in the key: e.g.
``x_abs_u_u_kg_m`` is X_|u|u in N/(m/s)^2 = kg/m, ``n_r_kg_m2_s`` is N_r in N m/(rad/s).
Every block carries a ``source:`` note saying where its numbers come from.
Frames and signs: ``companion.frames``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

from companion.config.schema import (ConfigError, choice, integer, load_yaml_file, number, parse_section,
                                     resolve_param_file, text)

INF = math.inf
DOF_NAMES = ("surge", "sway", "yaw", "roll")


@dataclass(frozen=True, kw_only=True)
class Hull:
    length_m: float = number(0.1, 100.0)
    beam_m: float = number(0.01, 50.0)
    draft_m: float = number(0.0, 20.0)
    source: str = text()


@dataclass(frozen=True, kw_only=True)
class RigidBody:
    mass_kg: float = number(0.1, 1.0e6)
    yaw_inertia_kg_m2: float = number(0.0, 1.0e8)
    roll_inertia_kg_m2: float = number(0.0, 1.0e8, default=0.0)
    x_g_m: float = number(-50.0, 50.0, default=0.0)
    source: str = text()


@dataclass(frozen=True, kw_only=True)
class AddedMass:
    x_udot_kg: float = number(-1.0e6, 0.0)
    y_vdot_kg: float = number(-1.0e6, 0.0, default=0.0)
    y_rdot_kg_m: float = number(-1.0e6, 1.0e6, default=0.0)
    n_vdot_kg_m: float = number(-1.0e6, 1.0e6, default=0.0)
    n_rdot_kg_m2: float = number(-1.0e8, 0.0, default=0.0)
    k_pdot_kg_m2: float = number(-1.0e6, 0.0, default=0.0)
    source: str = text()


@dataclass(frozen=True, kw_only=True)
class Damping:
    """Damping and hydrodynamic cross terms.  Pure damping terms must be <= 0."""
    source: str = text()
    # surge, seed 001 eq. (7)
    x_u_kg_s: float = number(-INF, 0.0, default=0.0)
    x_abs_u_u_kg_m: float = number(-INF, 0.0, default=0.0)
    x_vr_kg: float = number(-INF, INF, default=0.0)
    x_rr_kg_m: float = number(-INF, INF, default=0.0)
    # sway, seed 001 eq. (8)
    y_v_kg_s: float = number(-INF, 0.0, default=0.0)
    y_abs_v_v_kg_m: float = number(-INF, 0.0, default=0.0)
    y_ur_kg: float = number(-INF, INF, default=0.0)
    y_uv_kg_m: float = number(-INF, INF, default=0.0)
    y_abs_v_r_kg: float = number(-INF, INF, default=0.0)
    y_r_kg_m_s: float = number(-INF, INF, default=0.0)
    # yaw, seed 001 eq. (9)
    n_v_kg_m_s: float = number(-INF, INF, default=0.0)
    n_abs_v_v_kg: float = number(-INF, INF, default=0.0)
    n_ur_kg_m: float = number(-INF, INF, default=0.0)
    n_uv_kg: float = number(-INF, INF, default=0.0)
    n_abs_v_r_kg_m: float = number(-INF, INF, default=0.0)
    n_r_kg_m2_s: float = number(-INF, 0.0, default=0.0)
    n_abs_r_r_kg_m2: float = number(-INF, 0.0, default=0.0)
    # roll, seed 000 eq. (2)
    k_p_kg_m2_s: float = number(-INF, 0.0, default=0.0)
    k_abs_p_p_kg_m2: float = number(-INF, 0.0, default=0.0)


@dataclass(frozen=True, kw_only=True)
class Restoring:
    roll_restoring_n_m: float = number(0.0, 1.0e8, default=0.0,
                                       doc="BG*W: K_res = -roll_restoring_n_m * sin(roll), seed 000 eq. (2)")
    surge_restoring_n: float = number(-1.0e6, 1.0e6, default=0.0, doc="X_res, seed 000 eq. (1)")
    source: str = text(default="")


@dataclass(frozen=True, kw_only=True)
class Windage:
    frontal_area_m2: float = number(0.0, 1.0e4, default=0.0)
    lateral_area_m2: float = number(0.0, 1.0e4, default=0.0)
    c_x: float = number(0.0, 2.0, default=0.5)
    c_y: float = number(0.0, 2.0, default=0.7)
    c_n: float = number(0.0, 1.0, default=0.08)
    source: str = text(default="")


@dataclass(frozen=True, kw_only=True)
class WaveResponse:
    drift_coefficient: float = number(0.0, 1.0, default=0.0,
                                      doc="R^2, squared reflection coefficient of the hull side in short waves (mean "
                                          "drift); longer waves pass under the hull and are reflected less, by "
                                          "Ursell's barrier R^2(k draft) (sitl/waves.py reflection_sq)")
    source: str = text(default="")


@dataclass(frozen=True, kw_only=True)
class Battery:
    voltage_v: float = number(6.0, 60.0)
    source: str = text(default="")


@dataclass(frozen=True, kw_only=True)
class Actuator:
    name: str = text()
    kind: str = choice(("thruster", "rudder", "roll_moment"))
    x_m: float = number(-50.0, 50.0, default=0.0)
    y_m: float = number(-50.0, 50.0, default=0.0)
    z_m: float = number(-50.0, 50.0, default=0.0)
    azimuth_deg: float = number(-180.0, 180.0, default=0.0, doc="thrust direction, 0 forward, 90 starboard")
    # thrusters
    curve: str = choice(("t200", "linear"), default="t200")
    max_forward_n: float = number(0.0, 1.0e6, default=0.0, doc="linear curve only")
    max_reverse_n: float = number(0.0, 1.0e6, default=0.0, doc="linear curve only")
    deadband_us: float = number(0.0, 200.0, default=0.0, doc="linear curve only; T200 has its measured band")
    lag_s: float = number(0.0, 60.0, default=0.1, doc="first-order lag of thrust / moment")
    thrust_deduction: float = number(0.0, 0.5, default=0.0, doc="h in (1 - h) X_prop, seed 001 eq. (7)")
    # rudders
    max_angle_deg: float = number(0.0, 60.0, default=0.0)
    max_rate_deg_s: float = number(0.0, 360.0, default=0.0)
    area_m2: float = number(0.0, 100.0, default=0.0)
    lift_slope_per_rad: float = number(0.0, 10.0, default=0.0)
    drag_coefficient_per_rad2: float = number(0.0, 10.0, default=0.0)
    # roll-moment actuators (fins / moving mass)
    max_moment_n_m: float = number(0.0, 1.0e5, default=0.0)
    # The ArduPilot output function (SERVOn_FUNCTION) that drives this actuator: the companion
    # finds its SERVOn by this function at connect (companion.firmware.bind_outputs).
    servo_function: int = integer(0, 200, default=0)
    # Which SERVOn it is wired to: the bundled SITL wires it there (0: its position + 1);
    # the companion uses it only for --output servo (function 0 names no output) and to
    # name the output in a fix it suggests.
    servo_channel: int = integer(0, 32, default=0)
    source: str = text(default="")


@dataclass(frozen=True, kw_only=True)
class VirtualInputs:
    """Seed 001's virtual inputs (X_prop, delta_1, delta_2), eqs. (16)-(18)."""
    thrust_deduction: float = number(0.0, 0.5)
    y_delta_n_rad: float = number(-INF, INF)
    n_delta_n_m_rad: float = number(-INF, INF)
    x_delta_delta_n_rad2: float = number(-INF, 0.0, default=0.0)
    max_thrust_n: float = number(0.0, 1.0e6)
    max_delta_rad: float = number(0.0, 10.0)
    source: str = text()


@dataclass(frozen=True, kw_only=True)
class Vehicle:
    name: str = text()
    description: str = text()
    frame: str = choice(("boat", "sub"), doc="ArduPilot Rover boat or ArduSub")
    dofs: tuple[str, ...] = choice(DOF_NAMES)
    hull: Hull
    rigid_body: RigidBody
    added_mass: AddedMass
    damping: Damping
    battery: Battery
    actuators: tuple[Actuator, ...]
    restoring: Restoring = field(default_factory=Restoring)
    windage: Windage = field(default_factory=Windage)
    wave_response: WaveResponse = field(default_factory=WaveResponse)
    virtual_inputs: VirtualInputs | None = None

    def actuator_index(self, name: str) -> int:
        for i, a in enumerate(self.actuators):
            if a.name == name:
                return i
        raise KeyError(name)


def _check_actuator(a: Actuator, file: str, key: str) -> None:
    if a.kind == "thruster" and a.curve == "linear" and a.max_forward_n <= 0.0:
        raise ConfigError(file, f"{key}.max_forward_n", "a linear-curve thruster needs max_forward_n > 0 (N)")
    if a.kind == "rudder":
        for name in ("max_angle_deg", "max_rate_deg_s", "area_m2", "lift_slope_per_rad"):
            if getattr(a, name) <= 0.0:
                raise ConfigError(file, f"{key}.{name}", "a rudder needs a value > 0")
    if a.kind == "roll_moment" and a.max_moment_n_m <= 0.0:
        raise ConfigError(file, f"{key}.max_moment_n_m", "a roll_moment actuator needs a value > 0 (N m)")


def parse_vehicle(data: dict, file: str | Path) -> Vehicle:
    file = str(file)
    vehicle = parse_section(Vehicle, data, file)
    if len(set(vehicle.dofs)) != len(vehicle.dofs) or "surge" not in vehicle.dofs:
        raise ConfigError(file, "dofs", f"must list distinct DOFs including surge, from {', '.join(DOF_NAMES)}")
    if "roll" in vehicle.dofs and vehicle.rigid_body.roll_inertia_kg_m2 <= 0.0:
        raise ConfigError(file, "rigid_body.roll_inertia_kg_m2", "must be > 0 when roll is a DOF")
    if "yaw" in vehicle.dofs and vehicle.rigid_body.yaw_inertia_kg_m2 <= 0.0:
        raise ConfigError(file, "rigid_body.yaw_inertia_kg_m2", "must be > 0 when yaw is a DOF")
    names = [a.name for a in vehicle.actuators]
    if len(set(names)) != len(names):
        raise ConfigError(file, "actuators", "actuator names must be unique")
    for i, a in enumerate(vehicle.actuators):
        _check_actuator(a, file, f"actuators[{i}]")
    wired = [a.servo_channel or i + 1 for i, a in enumerate(vehicle.actuators)]
    if len(set(wired)) != len(wired):
        raise ConfigError(file, "actuators", f"two actuators on one servo channel ({wired}); set distinct servo_channel")
    return vehicle


VEHICLE_DIR = Path(__file__).resolve().parents[2] / "params" / "vehicles"


def vehicle_path(name_or_path: str | Path) -> Path:
    """A vehicle given by name (``mu_asv``) resolves to ``params/vehicles/mu_asv.yaml``."""
    return resolve_param_file(name_or_path, VEHICLE_DIR)


def load_vehicle(name_or_path: str | Path) -> Vehicle:
    path = vehicle_path(name_or_path)
    return parse_vehicle(load_yaml_file(path), path)
