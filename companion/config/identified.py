"""Identified first-order vehicle files (seed 002 eqs. (7)-(8)): what ``companion identify`` writes.

A boat known only by its step tests: per DOF, a steady rate per unit input gain E and a time
constant tau, for each direction (seed 002 Tables 3-4 differ for port and starboard), and
the actuator pattern the input gain was applied to (PWM offset = 400 us x gain x weight).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from companion.config.schema import ConfigError, choice, integer, load_yaml_file, number, parse_section, text


@dataclass(frozen=True, kw_only=True)
class PatternEntry:
    actuator: str = text()
    weight: float = number(-1.0, 1.0, doc="PWM offset per unit input gain, in units of 400 us")


@dataclass(frozen=True, kw_only=True)
class CurvePoint:
    gain: float = number(1e-6, 1.0, doc="input gain of one surge step")
    e_per_gain: float = number(1e-6, 1e6, doc="steady rate / gain at that step, m/s or rad/s")
    tau_s: float = number(0.0, 1e4, default=0.0, doc="that step's time constant (0: the axis's tau)")


@dataclass(frozen=True, kw_only=True)
class StepFit:
    """One step test's fit, kept in the file beside the means the run uses (not read by it)."""
    direction: str = choice(("starboard", "port"))
    gain: float = number(1e-6, 1.0)
    surge_gain: float = number(0.0, 1.0, default=0.0)
    e_per_gain: float = number(-1e6, 1e6)
    tau_s: float = number(0.0, 1e4)
    r_squared: float = number(-1e6, 1.0, default=0.0)
    turned_rad: float = number(-1e6, 1e6, default=0.0, doc="the angle the step turned in its direction")
    used: int = integer(0, 1, default=1, doc="1: kept its rate and is in the means; 0: a righting moment stopped it at an angle")


LAYOUTS = ("rudder_throttle", "differential", "mains_lateral", "vectored", "throttle_only")
YAW_BY = ("rudder", "differential", "lateral")


@dataclass(frozen=True, kw_only=True)
class FirstOrderAxis:
    e_positive_per_gain: float = number(1e-6, 1e6, doc="steady rate per unit gain, m/s or rad/s")
    tau_positive_s: float = number(1e-3, 1e4)
    e_negative_per_gain: float = number(1e-6, 1e6)
    tau_negative_s: float = number(1e-3, 1e4)
    pattern: tuple[PatternEntry, ...] = ()
    fit_r_squared: float = number(0.0, 1.0, default=0.0)
    # optional (issue 11): E per gain at each step-tested gain, ascending.  A hull's speed goes
    # like sqrt(thrust), so E per gain falls with the gain and one average is wrong at every speed
    e_curve: tuple[CurvePoint, ...] = ()
    by: str = choice(YAW_BY + ("",), default="", doc="yaw only: what turns the boat")
    surge_gain: float = number(0.0, 1.0, default=0.0,
                               doc="yaw or roll: the surge gain held while it was identified (a rudder needs way on)")
    steps: tuple[StepFit, ...] = ()


@dataclass(frozen=True, kw_only=True)
class IdentifiedActuator:
    name: str = text()
    servo_function: int = integer(0, 200, default=0)
    servo_channel: int = integer(0, 32, default=0, doc="the SERVOn it is wired to; only --output servo needs it")


@dataclass(frozen=True, kw_only=True)
class IdentifiedVehicle:
    name: str = text()
    description: str = text(default="")
    frame: str = choice(("boat", "sub"))
    model: str = choice(("first_order",))
    actuators: tuple[IdentifiedActuator, ...]
    surge: FirstOrderAxis
    yaw: FirstOrderAxis | None = None
    roll: FirstOrderAxis | None = None     # a sub's roll rate (ArduSub's pilot roll axis)
    source: str = text(default="")
    layout: str = choice(LAYOUTS + ("",), default="")
    check: tuple[str, ...] = text(default=())


@dataclass(frozen=True, kw_only=True)
class LayoutAxis:
    """What ``companion init`` knows of an axis before any step test: which actuators move it."""
    pattern: tuple[PatternEntry, ...]
    by: str = choice(YAW_BY + ("",), default="")


@dataclass(frozen=True, kw_only=True)
class VehicleLayout:
    """``companion init``'s skeleton: the actuators and their patterns, no hull numbers.  The
    step tests run from it; ``identify`` turns it into an ``IdentifiedVehicle``."""
    name: str = text()
    description: str = text(default="")
    frame: str = choice(("boat", "sub"))
    model: str = choice(("first_order",))
    layout: str = choice(LAYOUTS)
    actuators: tuple[IdentifiedActuator, ...]
    surge: LayoutAxis
    yaw: LayoutAxis | None = None
    roll: LayoutAxis | None = None
    check: tuple[str, ...] = text(default=())
    source: str = text(default="")


def is_skeleton(data: dict) -> bool:
    """An init file: its surge axis has a pattern and no identified E yet."""
    surge = data.get("surge") if isinstance(data, dict) else None
    return isinstance(surge, dict) and "e_positive_per_gain" not in surge


def parse_layout(data: dict, file: str | Path) -> VehicleLayout:
    """An init skeleton, or the layout part of an identified file (so step tests can be re-run)."""
    if not is_skeleton(data):
        v = parse_identified(data, file)
        axis = lambda a: None if a is None else LayoutAxis(pattern=a.pattern, by=a.by)  # noqa: E731
        return VehicleLayout(name=v.name, description=v.description, frame=v.frame, model=v.model,
                             layout=v.layout or _guess_layout(v), actuators=v.actuators, surge=axis(v.surge),
                             yaw=axis(v.yaw), roll=axis(v.roll), check=v.check, source=v.source)
    lay = parse_section(VehicleLayout, data, file)
    _check_patterns(lay, file, ("surge", "yaw", "roll"))
    return lay


def _guess_layout(v: IdentifiedVehicle) -> str:
    """Files identified before init existed (mu_asv_identified: mains + a bow thruster)."""
    if v.yaw is None:
        return "throttle_only"
    return "mains_lateral" if not {p.actuator for p in v.yaw.pattern} & {p.actuator for p in v.surge.pattern} \
        else "differential"


def _check_patterns(v, file, axes) -> None:
    names = {a.name for a in v.actuators}
    for axis_name in axes:
        axis = getattr(v, axis_name)
        if axis is None:
            continue
        for i, p in enumerate(axis.pattern):
            if p.actuator not in names:
                raise ConfigError(file, f"{axis_name}.pattern[{i}].actuator",
                                  f"{p.actuator!r} is not an actuator; allowed: {', '.join(sorted(names))}")


def parse_identified(data: dict, file: str | Path) -> IdentifiedVehicle:
    if is_skeleton(data):
        raise ConfigError(file, "surge", "has no identified E yet (a companion init skeleton): run companion "
                                         "steptest and companion identify on it first")
    v = parse_section(IdentifiedVehicle, data, file)
    _check_patterns(v, file, ("surge", "yaw", "roll"))
    gains = [p.gain for p in v.surge.e_curve]
    if gains != sorted(gains) or len(set(gains)) != len(gains):
        raise ConfigError(file, "surge.e_curve", f"gains must be ascending and distinct, got {gains}")
    return v


def load_identified(path: str | Path) -> IdentifiedVehicle:
    return parse_identified(load_yaml_file(path), path)


def load_layout(path: str | Path) -> VehicleLayout:
    return parse_layout(load_yaml_file(path), path)
