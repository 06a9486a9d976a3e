"""Preflight: the autopilot's parameters and HEARTBEAT -> the problems that refuse a start.

Pure (REFERENCE.md section 1): why ArduPilot would silently drop what the companion sends,
outputs the vehicle file names that the autopilot does not drive, an autopilot that would keep
driving on the last command long after the companion is gone, the wrong frame, or MAVLink 2
signing that does not match.  The firmware-specific decisions (which GCS sysid parameter,
which SERVOn) are ``companion.firmware``'s; this module words the refusals.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping, Sequence

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from companion import firmware

MAX_OVERRIDE_TIME_S = 1.0  # the last override may hold this long after the companion dies or its link is cut
OVERRIDE_FIX = f"param set RC_OVERRIDE_TIME {MAX_OVERRIDE_TIME_S:g}"
OVERRIDE_OUTPUTS = ("rc-override", "rc-passthrough", "manual-control")
PILOT_SWITCH_OPTION = 46  # RCx_OPTION: ArduPilot's own override-disable switch, a pilot takeover switch too


def uses_overrides(output: str) -> bool:
    return output in OVERRIDE_OUTPUTS


@dataclass(frozen=True)
class PreflightInput:
    params: Mapping[str, float]
    output: str
    sysid: int                        # the companion's own sysid
    period_s: float                   # the control period
    binding_problems: Sequence[str] = ()

    @property
    def gcs_sysid(self) -> firmware.GcsSysid | None:
        return firmware.resolve_gcs_sysid(self.params)


def problems(p: PreflightInput) -> list[str]:
    """Every refusal, in the order the operator should fix them."""
    out = list(p.binding_problems)
    if uses_overrides(p.output):
        g = p.gcs_sysid
        if g is None:
            out.append(f"the autopilot has neither {' nor '.join(firmware.GCS_SYSID_PARAMS)}: cannot tell "
                       "whose overrides it accepts")
        elif g.value != p.sysid:
            out.append(f"autopilot {g.param} is {g.value} but the companion sends as sysid {p.sysid}: "
                       f"its overrides would be dropped; set {g.param}={p.sysid} or run with "
                       f"--sysid {g.value}")
        ot = p.params.get("RC_OVERRIDE_TIME", 3.0)
        if ot == 0:
            out.append(f"autopilot RC_OVERRIDE_TIME is 0: overrides are disabled; fix: {OVERRIDE_FIX}")
        elif 0 < ot < 3 * p.period_s:
            out.append(f"RC_OVERRIDE_TIME {ot:g} s is shorter than three control periods; fix: {OVERRIDE_FIX}")
        elif ot < 0 or ot > MAX_OVERRIDE_TIME_S:
            lasts = "forever" if ot < 0 else f"for {ot:g} s"
            out.append(f"autopilot RC_OVERRIDE_TIME is {ot:g} s: if the companion dies or its link is cut "
                       f"the boat keeps its last command {lasts}; fix: {OVERRIDE_FIX} (or start with "
                       f"--set-override-timeout)")
        if int(p.params.get("RC_OPTIONS", 0)) & 2:
            out.append("autopilot RC_OPTIONS bit 1 is set: it ignores MAVLink overrides")
    return out


def only_override_time_wrong(found: Sequence[str]) -> bool:
    """--set-override-timeout acts only when nothing else is wrong: a refusal changes nothing."""
    return all(OVERRIDE_FIX in p for p in found)


def override_time_ok(override_time_s: float, period_s: float) -> bool:
    return 3 * period_s <= override_time_s <= MAX_OVERRIDE_TIME_S


def pilot_switch_channels(params: Mapping[str, float]) -> list[int]:
    """RCx_OPTION 46 (RC override enable/disable): the pilot's switch."""
    return [c for c in range(1, 17) if int(params.get(f"RC{c}_OPTION", 0)) == PILOT_SWITCH_OPTION]


def param_names() -> tuple[list[str], tuple[str, ...]]:
    """(required, optional) parameters read on connect."""
    servo_fn = [f"SERVO{n}_FUNCTION" for n in range(1, firmware.SERVO_CHANNELS_READ + 1)]
    optional = firmware.GCS_SYSID_PARAMS + ("RC_OPTIONS", "RCMAP_ROLL", "RCMAP_THROTTLE")
    optional += tuple(f"RC{c}_{k}" for c in range(1, 9) for k in ("MIN", "MAX", "TRIM", "DZ"))
    optional += tuple(f"RC{c}_OPTION" for c in range(1, 17))
    return ["RC_OVERRIDE_TIME"] + servo_fn, optional


def frame_problem(frame: str, heartbeat_type: int, vehicle_name: str) -> str:
    """The vehicle file's frame against the autopilot's HEARTBEAT type: a boat file needs Rover
    with the boat frame (MAV_TYPE 11), a sub file ArduSub (12)."""
    want = {"boat": mavlink2.MAV_TYPE_SURFACE_BOAT, "sub": mavlink2.MAV_TYPE_SUBMARINE}[frame]
    got = heartbeat_type
    if got == want:
        return ""
    if frame == "boat" and got == mavlink2.MAV_TYPE_GROUND_ROVER:
        return ("the autopilot is a ground rover (HEARTBEAT type 10) but the vehicle file is a boat: set "
                "FRAME_CLASS 2 (boat) on the autopilot and reboot it")
    names = {mavlink2.MAV_TYPE_SURFACE_BOAT: "a Rover boat (type 11)",
             mavlink2.MAV_TYPE_SUBMARINE: "ArduSub (type 12)"}
    return (f"the vehicle file {vehicle_name} is for {names[want]} but the autopilot is "
            f"{names.get(got, f'HEARTBEAT type {got}')}: give the vehicle file of this vehicle")


def signing_problem(have_key: bool, bad_signatures: int, heartbeat_seen: bool, heartbeat_signed: bool) -> str:
    """MAVLink 2 signing that does not match: a wrong key (the autopilot's frames fail the
    check, none gets through) or no key against an autopilot that signs (it drops ours)."""
    if have_key and bad_signatures > 0 and not heartbeat_seen:
        return (f"the autopilot's frames fail the MAVLink 2 signing check ({bad_signatures} "
                f"with a bad signature): the --signing-key file does not hold the autopilot's signing "
                f"passphrase; give the file it was set up with")
    if not have_key and heartbeat_signed:
        return ("the autopilot uses MAVLink 2 signing and drops unsigned commands: run with --signing-key FILE "
                "(the file holding its signing passphrase)")
    return ""
