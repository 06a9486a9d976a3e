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
class FirstOrderAxis:
    e_positive_per_gain: float = number(1e-6, 1e6, doc="steady rate per unit gain, m/s or rad/s")
    tau_positive_s: float = number(1e-3, 1e4)
    e_negative_per_gain: float = number(1e-6, 1e6)
    tau_negative_s: float = number(1e-3, 1e4)
    pattern: tuple[PatternEntry, ...] = ()
    fit_r_squared: float = number(0.0, 1.0, default=0.0)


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
    source: str = text(default="")


def parse_identified(data: dict, file: str | Path) -> IdentifiedVehicle:
    v = parse_section(IdentifiedVehicle, data, file)
    names = {a.name for a in v.actuators}
    for axis_name in ("surge", "yaw"):
        axis = getattr(v, axis_name)
        if axis is None:
            continue
        for i, p in enumerate(axis.pattern):
            if p.actuator not in names:
                raise ConfigError(file, f"{axis_name}.pattern[{i}].actuator",
                                  f"{p.actuator!r} is not an actuator; allowed: {', '.join(sorted(names))}")
    return v


def load_identified(path: str | Path) -> IdentifiedVehicle:
    return parse_identified(load_yaml_file(path), path)
