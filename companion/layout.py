"""``companion init``'s pure part: the autopilot's parameters in, the boat's actuator layout and
an identified-vehicle skeleton out (no I/O, no clock).

What it reads: FRAME_CLASS / FRAME_TYPE (Rover) or FRAME_CONFIG (ArduSub), every
SERVOn_FUNCTION, SERVOn_REVERSED and the MOT_ parameters.  What it finds:

- ``rudder_throttle``: GroundSteering 26 + Throttle 70 (Rover's default wiring, the motorboat);
- ``differential``: ThrottleLeft/Right 73/74 (skid steering: the BlueBoat-class catamaran);
- ``mains_lateral``: mains (70 or 73/74) + RCIN passthrough / scripting outputs (a bow or stern
  thruster the companion drives through RC overrides on that RC channel);
- ``vectored``: ArduSub's vectored frame, Motor1..6;
- ``throttle_only``: a throttle and nothing that steers (surge only).

What it cannot know it does not write: no E, no time constant, no hull coefficient.  Every
field a user must still check (which way a rudder turns, which RCIN output is the bow
thruster) is listed under ``check:`` and marked ``# CHECK`` in the file.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

from companion.firmware import ServoFunction, function_name, is_rcin

FRAME_CLASS_BOAT = 2
SUB_FRAME_VECTORED = 1
SUB_FRAME_NAMES = {0: "BlueROV1", 1: "Vectored", 2: "Vectored_6DOF", 3: "Vectored_6DOF_90", 4: "SimpleROV-3",
                   5: "SimpleROV-4", 6: "SimpleROV-5", 7: "Custom"}
ROVER_FRAME_CLASS_NAMES = {0: "Undefined", 1: "Rover", 2: "Boat", 3: "BalanceBot"}
SERVO_OUTPUTS = 16


class LayoutError(Exception):
    """The autopilot's set-up is not a layout init knows: one line, the fix included."""


@dataclass(frozen=True)
class Output:
    name: str
    servo_function: int
    servo_channel: int
    reversed: bool = False


@dataclass(frozen=True)
class Layout:
    kind: str                                   # companion.config.identified.LAYOUTS
    frame: str                                  # boat | sub
    outputs: tuple[Output, ...]
    surge: tuple[tuple[str, float], ...]        # (actuator, weight) per unit gain
    yaw: tuple[tuple[str, float], ...] = ()
    yaw_by: str = ""
    roll: tuple[tuple[str, float], ...] = ()
    check: tuple[str, ...] = ()
    notes: tuple[str, ...] = ()                 # what init read that matters (MOT_ limits)


def _functions(params: Mapping[str, float]) -> dict[int, int]:
    """SERVOn -> function, for the outputs that have one."""
    out = {}
    for n in range(1, SERVO_OUTPUTS + 1):
        fn = int(params.get(f"SERVO{n}_FUNCTION", 0))
        if fn:
            out[n] = fn
    return out


def _first(fns: dict[int, int], fn: int) -> int | None:
    chans = [c for c, f in sorted(fns.items()) if f == fn]
    return chans[0] if chans else None


def _out(params, name, fn, ch) -> Output:
    return Output(name, fn, ch, bool(int(params.get(f"SERVO{ch}_REVERSED", 0))))


def _mot_notes(params: Mapping[str, float]) -> tuple[str, ...]:
    """Rover's MANUAL mode shapes the throttle the companion overrides: say so where it is not plain."""
    notes = []
    thr_max, thr_min = params.get("MOT_THR_MAX"), params.get("MOT_THR_MIN")
    if thr_max is not None and thr_max < 100:
        notes.append(f"MOT_THR_MAX is {thr_max:g} %: the firmware caps the throttle there, so the step tests' top "
                     f"gains are not what they say")
    if thr_min:
        notes.append(f"MOT_THR_MIN is {thr_min:g} %: small throttle commands jump to it (a dead band at 1500 us)")
    expo = params.get("MOT_THST_EXPO")
    if expo:
        notes.append(f"MOT_THST_EXPO is {expo:g}: thrust is linearised by the firmware; the identified E curve "
                     f"includes it")
    slew = params.get("MOT_SLEWRATE")
    if slew is not None and 0 < slew < 100:
        notes.append(f"MOT_SLEWRATE is {slew:g} %/s: the throttle ramps, which lengthens the identified tau")
    return tuple(notes)


def detect(params: Mapping[str, float], vehicle_type: str = "rover") -> Layout:
    """The layout of an ArduPilot Rover boat or an ArduSub frame from its parameters."""
    if vehicle_type == "sub" or "FRAME_CONFIG" in params:
        return _detect_sub(params)
    fc = params.get("FRAME_CLASS")
    if fc is None:
        raise LayoutError("the autopilot has no FRAME_CLASS (not ArduPilot Rover) and no FRAME_CONFIG (not ArduSub): "
                          "init knows Rover boats and ArduSub")
    if int(fc) != FRAME_CLASS_BOAT:
        raise LayoutError(f"FRAME_CLASS is {int(fc)} ({ROVER_FRAME_CLASS_NAMES.get(int(fc), '?')}), not 2 (Boat): "
                          f"param set FRAME_CLASS 2 and reboot")
    fns = _functions(params)
    steer, thr = _first(fns, ServoFunction.GROUND_STEERING), _first(fns, ServoFunction.THROTTLE)
    left, right = _first(fns, ServoFunction.THROTTLE_LEFT), _first(fns, ServoFunction.THROTTLE_RIGHT)
    extra = [(c, f) for c, f in sorted(fns.items())
             if is_rcin(f) or ServoFunction.SCRIPTING1 <= f <= ServoFunction.SCRIPTING16]
    check: list[str] = []
    outputs: list[Output] = []
    if left and right:
        outputs += [_out(params, "main_port", ServoFunction.THROTTLE_LEFT, left),
                    _out(params, "main_starboard", ServoFunction.THROTTLE_RIGHT, right)]
        surge = (("main_port", 1.0), ("main_starboard", 1.0))
        kind, yaw, yaw_by = "differential", (("main_port", 1.0), ("main_starboard", -1.0)), "differential"
        check.append("yaw.pattern: port ahead and starboard astern must turn the bow to starboard (yaw rate > 0); "
                     "if it turns to port, swap the weights' signs")
    elif thr:
        outputs.append(_out(params, "throttle", ServoFunction.THROTTLE, thr))
        surge = (("throttle", 1.0),)
        kind, yaw, yaw_by = "throttle_only", (), ""
        if steer:
            outputs.insert(0, _out(params, "rudder", ServoFunction.GROUND_STEERING, steer))
            kind, yaw, yaw_by = "rudder_throttle", (("rudder", 1.0),), "rudder"
            check.append("yaw.pattern: a rudder PWM above 1500 us must turn the bow to starboard (yaw rate > 0) "
                         "while moving ahead; if not, set the weight to -1.0 (or SERVO"
                         f"{steer}_REVERSED)")
    else:
        found = ", ".join(f"SERVO{c} {function_name(f)}" for c, f in sorted(fns.items())) or "none"
        raise LayoutError(f"no output drives the boat ahead (SERVOn_FUNCTION found: {found}): set Throttle 70 "
                          f"(param set SERVO3_FUNCTION 70) or ThrottleLeft/Right 73/74")
    if extra:
        for i, (c, f) in enumerate(extra):
            outputs.append(_out(params, "bow" if i == 0 else f"lateral{i + 1}", f, c))
        kind, yaw, yaw_by = "mains_lateral", (("bow", 1.0),), "lateral"
        check.append(f"actuators: SERVO{extra[0][0]} ({function_name(extra[0][1])}) is taken as the bow thruster; "
                     f"if it is a stern thruster set yaw.pattern's weight to -1.0")
        check.append("yaw.pattern: the bow thruster above 1500 us must push the bow to starboard")
        if len(extra) > 1:
            check.append("actuators: only the first lateral output is step-tested; the others stay neutral")
    check.append("surge.pattern: each main output above 1500 us must push the boat ahead (SERVOn_REVERSED)")
    return Layout(kind, "boat", tuple(outputs), surge, yaw, yaw_by, (), tuple(check), _mot_notes(params))


# ArduSub mixes the pilot's axes onto its motors itself (AP_Motors6DOF, SUB_FRAME_VECTORED:
# forward onto Motor1-4, roll onto Motor5-6).  The companion's rc-override backend drives those
# axes, one actuator per axis named by the Motor function whose stick channel it is
# (companion.runtime.output.SUB_MOTOR_CHANNEL: Motor1 -> ch5 forward, Motor2 -> ch2 roll), so
# the skeleton has the two axes surge-roll needs, not six thrusters the mixer already owns.
SUB_FORWARD_FUNCTION, SUB_ROLL_FUNCTION = 33, 34


def _detect_sub(params: Mapping[str, float]) -> Layout:
    frame = int(params.get("FRAME_CONFIG", -1))
    if frame != SUB_FRAME_VECTORED:
        raise LayoutError(f"FRAME_CONFIG is {frame} ({SUB_FRAME_NAMES.get(frame, '?')}): init knows ArduSub's "
                          f"Vectored frame only: param set FRAME_CONFIG 1")
    fns = _functions(params)
    motors = {f - ServoFunction.MOTOR1 + 1: c for c, f in fns.items() if ServoFunction.MOTOR1 <= f <= ServoFunction.MOTOR8}
    missing = [m for m in range(1, 7) if m not in motors]
    if missing:
        raise LayoutError(f"the Vectored frame needs Motor1..6; no SERVOn_FUNCTION is Motor{missing[0]} "
                          f"({ServoFunction.MOTOR1 + missing[0] - 1}): param set SERVO{missing[0]}_FUNCTION "
                          f"{ServoFunction.MOTOR1 + missing[0] - 1}")
    outputs = (Output("forward", SUB_FORWARD_FUNCTION, motors[1]), Output("roll", SUB_ROLL_FUNCTION, motors[2]))
    check = ["actuators: forward and roll are ArduSub's pilot axes (RC override ch5 forward, ch2 roll); its "
             "Vectored mixer spreads them over Motor1-6, so check MOT_n_DIRECTION with the thrusters in the water "
             "(QGroundControl's motor test) before the step tests"]
    rev = [m for m in range(1, 7) if params.get(f"MOT_{m}_DIRECTION", 1) < 0]
    notes = (f"MOT_n_DIRECTION is -1 for motor(s) {', '.join(map(str, rev))}",) if rev else ()
    return Layout("vectored", "sub", outputs, (("forward", 1.0),), (), "", (("roll", 1.0),), tuple(check), notes)


def skeleton_text(layout: Layout, name: str, read: Mapping[str, float], firmware: str = "") -> str:
    """The init file: YAML written by hand so each field to check carries a ``# CHECK`` comment
    (a YAML dumper would drop it).  Loads as ``VehicleLayout``."""
    def pattern(entries):
        return "[" + ", ".join(f"{{actuator: {a}, weight: {w:.1f}}}" for a, w in entries) + "]"

    def q(s: str) -> str:
        return '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"'

    lines = [f"# Written by companion init{(' from ' + firmware) if firmware else ''}: the actuator layout only.",
             "# No E, no time constant, no hull coefficient: `companion steptest --vehicle THIS` then",
             "# `companion identify LOG --vehicle THIS --out FILE` measure them.  Fields marked CHECK are",
             "# guesses from the autopilot's parameters that only you can confirm on the boat.",
             f"name: {q(name)}",
             f"description: {q(f'{name}: {layout.kind} layout read from the autopilot')}",
             f"frame: {layout.frame}", "model: first_order", f"layout: {layout.kind}", "actuators:"]
    for o in layout.outputs:
        note = f"  # CHECK: SERVO{o.servo_channel}_REVERSED is 1" if o.reversed else ""
        if o.name.startswith(("bow", "lateral")):
            note = "  # CHECK: which thruster this RC passthrough output is"
        lines.append(f"  - {{name: {o.name}, servo_function: {o.servo_function}, servo_channel: {o.servo_channel}}}"
                     f"{note}")
    lines += ["surge:", f"  pattern: {pattern(layout.surge)}  # CHECK: every main output pushes ahead above 1500 us"]
    if layout.yaw:
        lines += ["yaw:", f"  by: {layout.yaw_by}",
                  f"  pattern: {pattern(layout.yaw)}  # CHECK: a positive gain turns the bow to starboard"]
    if layout.roll:
        lines += ["roll:", f"  pattern: {pattern(layout.roll)}  # CHECK: a positive gain rolls to starboard"]
    lines.append("check:")
    lines += [f"  - {q(c)}" for c in layout.check]
    read_text = ", ".join(f"{k} {v:g}" for k, v in sorted(read.items()))
    src = f"companion init read {read_text}."
    if layout.notes:
        src += " " + " ".join(layout.notes)
    lines.append(f"source: {q(src)}")
    return "\n".join(lines) + "\n"


def relevant_params(params: Mapping[str, float]) -> dict[str, float]:
    """What init records in the file's source note: the frame, the assigned outputs, MOT_."""
    keep = {}
    for k, v in params.items():
        if k in ("FRAME_CLASS", "FRAME_TYPE", "FRAME_CONFIG") or k.startswith("MOT_THR") or k in (
                "MOT_PWM_TYPE", "MOT_SLEWRATE", "MOT_THST_EXPO"):
            keep[k] = v
        elif k.startswith("SERVO") and k.endswith("_FUNCTION") and v:
            keep[k] = v
    return keep
