"""Manual override: raw sticks and buttons to a manual command and mode requests.  Pure.

Axis shaping per DOF: dead zone (rescaled so the output starts at 0 at its edge), expo
(y = (1 - e) x + e x^3), inversion, scale.  Buttons act on their press (edge), except the
dead-man, which must be held.
"""
from __future__ import annotations

from dataclasses import dataclass, field

from companion.config.joystick import AxisMap, JoystickConfig


@dataclass(frozen=True)
class StickState:
    """What a source reports: axes in -1..1, buttons pressed, when it last spoke."""
    axes: dict[int, float] = field(default_factory=dict)
    buttons: frozenset[int] = frozenset()
    stamp_s: float | None = None
    connected: bool = True
    pressed: frozenset[int] | None = None   # went down since the last poll (a tap inside one tick counts)


@dataclass(frozen=True)
class ManualCommand:
    surge: float = 0.0
    yaw: float = 0.0
    lateral: float = 0.0
    roll: float = 0.0


@dataclass(frozen=True)
class ButtonEvents:
    toggle_mode: bool = False
    arm: bool = False
    disarm: bool = False


def shape(x: float, m: AxisMap) -> float:
    x = max(-1.0, min(1.0, x))
    if m.invert:
        x = -x
    mag = abs(x)
    if mag <= m.deadzone:
        return 0.0
    mag = (mag - m.deadzone) / (1.0 - m.deadzone)
    mag = (1.0 - m.expo) * mag + m.expo * mag ** 3
    return (mag if x > 0 else -mag) * m.scale


def command(cfg: JoystickConfig, sticks: StickState) -> ManualCommand:
    out = {}
    for dof in ("surge", "yaw", "lateral", "roll"):
        m = getattr(cfg.axes, dof)
        out[dof] = shape(sticks.axes.get(m.axis, 0.0), m) if m is not None else 0.0
    return ManualCommand(**out)


def button_events(cfg: JoystickConfig, previous: frozenset[int], now: frozenset[int],
                  pressed: frozenset[int] | None = None) -> ButtonEvents:
    pressed = pressed if pressed is not None else now - previous
    b = cfg.buttons
    return ButtonEvents(toggle_mode=b.toggle_mode in pressed if b.toggle_mode is not None else False,
                        arm=b.arm in pressed if b.arm is not None else False,
                        disarm=b.disarm in pressed if b.disarm is not None else False)


def deadman_held(cfg: JoystickConfig, sticks: StickState) -> bool:
    return cfg.buttons.deadman is None or cfg.buttons.deadman in sticks.buttons


def stick_fresh(cfg: JoystickConfig, sticks: StickState, now_s: float) -> bool:
    return sticks.connected and sticks.stamp_s is not None and now_s - sticks.stamp_s <= cfg.timeout_s
