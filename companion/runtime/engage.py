"""Engage and transfer: who drives (the loops or the pilot's sticks) and the bumpless switch.  Pure.

MANUAL takes effect on the next tick; back to AUTO the loops restart from the current state
(the caller resets the controllers) and for ``TRANSFER_S`` the outputs move at most the
configured slew per tick from the sticks' last outputs (``slew``).  ``manual_faults``: what
manual driving adds to the safety machine (a lost stick, a released dead-man).
"""
from __future__ import annotations

from dataclasses import dataclass

from companion import manual
from companion.names import NamedEnum
from companion.safety import Fault, FaultCode

TRANSFER_S = 2.0  # after MANUAL -> AUTO, outputs move at most the configured slew per tick for this long
DEFAULT_SLEW_US_PER_TICK = 10.0


class ControlMode(NamedEnum):
    AUTO = "AUTO"
    MANUAL = "MANUAL"


@dataclass(frozen=True)
class Transfer:
    """A bumpless MANUAL -> AUTO transfer in progress (``active``) until ``until_s`` and the
    outputs have caught up with the loops."""
    active: bool = False
    until_s: float = 0.0


def start_transfer(now_s: float, last_pwm) -> Transfer:
    return Transfer(active=last_pwm is not None, until_s=now_s + TRANSFER_S)


def slew(t: Transfer, last_pwm: tuple[float, ...] | None, pwm: tuple[float, ...], step_us: float,
         now_s: float) -> tuple[tuple[float, ...], Transfer]:
    """The outputs of this tick during a transfer, and the transfer after it."""
    if not t.active or last_pwm is None:
        return pwm, t
    out = tuple(p0 + max(-step_us, min(step_us, p - p0)) for p0, p in zip(last_pwm, pwm))
    if now_s >= t.until_s and all(abs(a - b) < 1e-6 for a, b in zip(out, pwm)):
        t = Transfer(False, t.until_s)
    return out, t


def toggled(mode: ControlMode) -> ControlMode:
    return ControlMode.MANUAL if mode == ControlMode.AUTO else ControlMode.AUTO


def manual_faults(cfg, sticks: manual.StickState, mode: ControlMode, now_s: float) -> tuple[Fault, ...]:
    if mode != ControlMode.MANUAL:
        return ()
    if not manual.stick_fresh(cfg, sticks, now_s):
        return (Fault(FaultCode.JOYSTICK_LOST, "joystick lost"),)
    if not manual.deadman_held(cfg, sticks):
        return (Fault(FaultCode.DEADMAN, "dead-man button released"),)
    return ()


def announcement(mode: ControlMode) -> str:
    return f"{mode}" + (": pilot's sticks" if mode == ControlMode.MANUAL else ": controllers from the current state")


def ground_engaged(source: str, was: bool, rc_us: int | None, on_us: float, off_us: float,
                   commanded: bool) -> bool:
    """Is the companion in command by the operator's choice (the controller file's ``engage``)?
    ``rc``: a switch with hysteresis (between ``off_us`` and ``on_us`` it stays as it was; no RC
    value yet: out of command); ``command``: the last COMMAND_LONG; ``always``: yes.  The safety
    machine still decides whether it may command at all (the autopilot's modes and failsafes first)."""
    if source == "always":
        return True
    if source == "command":
        return commanded
    if rc_us is None or rc_us == 0:
        return False
    if rc_us >= on_us:
        return True
    if rc_us <= off_us:
        return False
    return was
