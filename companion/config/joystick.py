"""Manual-override files (``params/joystick/*.yaml``): where the sticks come from and what they do."""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from companion.config.schema import choice, integer, load_yaml_file, number, parse_section, resolve_param_file, text


@dataclass(frozen=True, kw_only=True)
class AxisMap:
    axis: int = integer(0, 31, doc="joystick axis number (MANUAL_CONTROL: 0 x, 1 y, 2 z, 3 r)")
    invert: bool | None = None
    deadzone: float = number(0.0, 0.9, default=0.05, doc="share of the travel around centre that reads 0")
    expo: float = number(0.0, 1.0, default=0.0, doc="0 linear .. 1 cubic")
    scale: float = number(0.0, 1.0, default=1.0, doc="share of the DOF's full authority at full stick")


@dataclass(frozen=True, kw_only=True)
class Axes:
    surge: AxisMap | None = None
    yaw: AxisMap | None = None
    lateral: AxisMap | None = None
    roll: AxisMap | None = None


@dataclass(frozen=True, kw_only=True)
class Buttons:
    toggle_mode: int | None = integer(0, 31, default=None, doc="press: AUTO <-> MANUAL")
    deadman: int | None = integer(0, 31, default=None, doc="if set, MANUAL drives only while held")
    arm: int | None = integer(0, 31, default=None)
    disarm: int | None = integer(0, 31, default=None)


@dataclass(frozen=True, kw_only=True)
class JoystickConfig:
    name: str = text()
    source: str = choice(("linux", "pygame", "mavlink"), doc="linux js device, pygame, or MANUAL_CONTROL from a GCS")
    device: str = text(default="/dev/input/js0")
    trusted_sysids: tuple[int, ...] = integer(1, 255, default=())
    timeout_s: float = number(0.05, 10.0, default=0.5, doc="silence in MANUAL longer than this: neutral")
    axes: Axes = field(default_factory=Axes)
    buttons: Buttons = field(default_factory=Buttons)
    transfer_slew_us_per_tick: float = number(1.0, 800.0, default=10.0,
                                              doc="PWM change per tick allowed right after MANUAL -> AUTO")
    source_note: str = text(default="")


JOYSTICK_DIR = Path(__file__).resolve().parents[2] / "params" / "joystick"


def load_joystick(name_or_path: str | Path) -> JoystickConfig:
    p = resolve_param_file(name_or_path, JOYSTICK_DIR)
    return parse_section(JoystickConfig, load_yaml_file(p), p)
