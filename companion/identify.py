"""``companion identify LOG``: seed 002's identification from a step-test log.

Per step: eq. (8) fitted to the travelled distance (mm, from the step's starting point) for
surge steps, eq. (7) to the yaw rate (rad/s) for rotation steps and to the roll rate (rad/s)
for a sub's roll steps.  Prints a table shaped like
seed 002's Tables 2-4 with the fit quality, and writes an identified first-order vehicle file.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from companion.identification import FirstOrderFit, fit_distance, fit_rate, fit_rate_about_mean
from companion.plot import read_log


@dataclass(frozen=True)
class StepResult:
    test: str          # surge, yaw_starboard, yaw_port, roll_starboard, roll_port
    input_gain: float
    fit: FirstOrderFit
    surge_gain: float = 0.0   # yaw / roll steps taken while moving (a rudder's): the surge gain held
    turned: float = 0.0       # rate steps: the angle turned in the step's direction (rad)

    @property
    def e_per_gain(self) -> float:
        return self.fit.gain_e / self.input_gain


def identify_log(path: Path) -> list[StepResult]:
    from companion.runlog import resolve_csv
    c = read_log(resolve_csv(path))
    names = c["step"]
    out = []
    i = 0
    while i < len(names):
        name = names[i]
        j = i + 1        # (an empty step name reads as NaN, which equals nothing, itself included)
        while j < len(names) and names[j] == name:
            j += 1
        if isinstance(name, str) and name.split(" ")[0] in ("surge", "yaw+", "yaw-", "roll+", "roll-") and j - i > 20:
            words = name.split(" ")
            kind, g = words[0], float(words[1])
            at = float(words[3]) if len(words) >= 4 and words[2] == "at" else 0.0
            t = c["t_s"][i:j] - c["t_s"][i]
            if kind == "surge":
                d = np.hypot(c["north_m"][i:j] - c["north_m"][i], c["east_m"][i:j] - c["east_m"][i]) * 1000.0
                out.append(StepResult("surge", g, fit_distance(t, d)))
            else:
                sign = 1.0 if kind.endswith("+") else -1.0
                axis = kind[:-1]                     # yaw or roll: eq. (7) on that rate
                r = c[f"{axis}_rate_rad_s"][i:j]
                if "attitude_age_s" in c:
                    # each rate at the time the autopilot measured it, once: not the loop's tick time
                    ts = c["t_s"][i:j] - c["attitude_age_s"][i:j] - c["t_s"][i]
                    ts, first = np.unique(np.round(ts, 4), return_index=True)
                    keep = ts >= 0.0
                    t, r = ts[keep], r[first][keep]
                turned = float(np.sum(np.diff(t) * 0.5 * (r[1:] + r[:-1]))) * sign if len(r) > 1 else 0.0
                # roll swings with the angle about its mean rate (the righting moment): E is that mean
                fit = fit_rate_about_mean(t, sign * r) if axis == "roll" else fit_rate(t, sign * r)
                out.append(StepResult(f"{axis}_starboard" if sign > 0 else f"{axis}_port", g, fit, at, turned))
        i = j
    return out


def averages(results: list[StepResult]) -> dict[str, tuple[float, float, float]]:
    """Per test: (mean E / input gain, mean tau, min R^2); roll over the steps that kept rolling."""
    out = {}
    for test in ("surge", "yaw_starboard", "yaw_port", "roll_starboard", "roll_port"):
        sel = [r for r in results if r.test == test and (not test.startswith("roll") or sustained(r))]
        if sel:
            out[test] = (float(np.mean([r.e_per_gain for r in sel])), float(np.mean([r.fit.time_constant_s for r in sel])),
                         float(min(r.fit.r_squared for r in sel)))
    return out


def table(results: list[StepResult]) -> str:
    lines = [f"{'test':<15}{'input gain':>11}{'E':>10}{'E/gain':>10}{'tau s':>8}{'R^2':>9}  (surge E in mm/s, yaw and roll in rad/s)"]
    for r in results:
        held = r.test.startswith("roll") and not sustained(r)
        lines.append(f"{r.test:<15}{r.input_gain:>11.4f}{r.fit.gain_e:>10.3f}{r.e_per_gain:>10.3f}"
                     f"{r.fit.time_constant_s:>8.2f}{r.fit.r_squared:>9.4f}"
                     + ("  held at an angle: not used" if held else "")
                     + (f"  at surge gain {r.surge_gain:g}" if r.test.startswith("roll") and r.surge_gain else ""))
    for test, (e, tau, r2) in averages(results).items():
        lines.append(f"{test + ' average':<26}{'':>10}{e:>10.3f}{tau:>8.2f}{r2:>9.4f}")
    return "\n".join(lines)


def identified_vehicle(name: str, frame: str, actuators: list[dict], mains: list[str], bow: str | None,
                       results: list[StepResult]) -> dict:
    av = averages(results)
    e_s, tau_s, r2_s = av["surge"]
    doc = {"name": name, "description": f"{name}, identified from step tests (seed 002 eqs. 7-8)",
           "frame": frame, "model": "first_order", "actuators": actuators,
           "surge": {"e_positive_per_gain": round(e_s / 1000.0, 4), "tau_positive_s": round(tau_s, 3),
                     "e_negative_per_gain": round(e_s / 1000.0, 4), "tau_negative_s": round(tau_s, 3),
                     "pattern": [{"actuator": m, "weight": 1.0} for m in mains], "fit_r_squared": round(r2_s, 4)},
           "source": "companion identify: averages over the step tests' input gains; astern surge was not "
                     "step-tested and is taken equal to ahead"}
    if bow and "yaw_starboard" in av and "yaw_port" in av:
        (ep, tp, r2p), (en, tn, r2n) = av["yaw_starboard"], av["yaw_port"]
        doc["yaw"] = {"e_positive_per_gain": round(ep, 4), "tau_positive_s": round(tp, 3),
                      "e_negative_per_gain": round(en, 4), "tau_negative_s": round(tn, 3),
                      "pattern": [{"actuator": bow, "weight": 1.0}], "fit_r_squared": round(min(r2p, r2n), 4)}
    return doc


def e_curve(results: list[StepResult]) -> list[dict]:
    """Surge E per gain (m/s) at each tested gain, ascending, repeats averaged: the curve
    ``FirstOrderModel`` interpolates (speed goes like sqrt(gain), so E per gain falls)."""
    by_gain: dict[float, list[tuple[float, float]]] = {}
    for r in results:
        if r.test == "surge" and r.fit.gain_e > 0:
            by_gain.setdefault(round(r.input_gain, 6), []).append((r.e_per_gain / 1000.0, r.fit.time_constant_s))
    return [{"gain": g, "e_per_gain": round(float(np.mean([e for e, _ in v])), 4),
             "tau_s": round(float(np.mean([t for _, t in v])), 3)} for g, v in sorted(by_gain.items())]


def identified_from_layout(layout, results: list[StepResult]) -> dict:
    """The identified file of an init skeleton's layout: its patterns, the fitted E curve and
    tau for surge, and yaw from the steps taken while moving when there are any (a rudder's;
    the speed the run will hold), else at rest."""
    surge = [r for r in results if r.test == "surge"]
    if not surge:
        raise ValueError("identification failed: the log has no surge step")
    curve = e_curve(results)
    e_s = float(np.mean([r.e_per_gain for r in surge])) / 1000.0
    tau_s = float(np.mean([r.fit.time_constant_s for r in surge]))
    pattern = lambda axis: [{"actuator": e.actuator, "weight": e.weight} for e in axis.pattern]  # noqa: E731
    doc = {"name": f"{layout.name}_identified" if not layout.name.endswith("_identified") else layout.name,
           "description": f"{layout.name}, identified from step tests (seed 002 eqs. 7-8)",
           "frame": layout.frame, "model": "first_order", "layout": layout.layout,
           "actuators": [{"name": a.name, "servo_function": a.servo_function, "servo_channel": a.servo_channel}
                         for a in layout.actuators],
           "surge": {"e_positive_per_gain": round(e_s, 4), "tau_positive_s": round(tau_s, 3),
                     "e_negative_per_gain": round(e_s, 4), "tau_negative_s": round(tau_s, 3),
                     "pattern": pattern(layout.surge),
                     "fit_r_squared": round(float(min(r.fit.r_squared for r in surge)), 4), "e_curve": curve}}
    notes = ["companion identify: surge E per gain and tau at each tested gain in e_curve (the run "
             "interpolates them at its set-point speed), e_positive_per_gain their mean; astern surge was "
             "not step-tested and is taken equal to ahead"]
    yaw = [r for r in results if r.test.startswith("yaw")]
    if layout.yaw is not None and yaw:
        moving = [r for r in yaw if r.surge_gain > 0]
        sel = moving or yaw
        stb = [r for r in sel if r.test == "yaw_starboard" and r.fit.gain_e > 0]
        port = [r for r in sel if r.test == "yaw_port" and r.fit.gain_e > 0]
        if stb and port:
            doc["yaw"] = _per_direction(stb, port, pattern(layout.yaw), by=layout.yaw.by)
            if moving:
                doc["yaw"]["surge_gain"] = round(moving[0].surge_gain, 4)
                notes.append(f"yaw identified at surge gain {moving[0].surge_gain:g} (the cruise speed); a rudder's "
                             f"E and tau are scaled with speed at run time as Nomoto's model scales them (K ~ U, "
                             f"T ~ 1/U), a thruster's are not")
        else:
            notes.append("yaw: a turning direction gave no positive fit (check yaw.pattern's sign): no yaw axis")
    roll = [r for r in results if r.test.startswith("roll")]
    if layout.roll is not None and roll:
        axis_doc = _rate_axis(roll, "roll", pattern(layout.roll))
        if axis_doc is None:
            notes.append("roll: no roll step kept rolling in both directions (a righting moment held an angle, or "
                         "roll.pattern's sign is wrong): no roll axis; re-run steptest with larger --roll-gains")
        else:
            doc["roll"] = axis_doc
            held = sorted({r.input_gain for r in roll if not sustained(r)})
            notes.append(f"roll: eq. (7) on the roll rate, E and tau per direction averaged over the roll steps that "
                         f"kept rolling, at rest and at surge gain {axis_doc['surge_gain']:g} (roll.steps lists each "
                         f"fit)" + (f"; gain(s) {', '.join(f'{g:g}' for g in held)} stopped at an angle (a righting "
                                    f"moment) and are not used" if held else ""))
    doc["check"] = list(layout.check)
    doc["source"] = "; ".join(notes)
    return doc


# a roll step that turned the vehicle less than half a revolution did not keep rolling: a
# righting moment (a sub's buoyancy above its weight) balanced it at an angle, which lies within
# +-180 deg.  Eq. (7) then fits the angle's settling, not a rate lag (the real ArduSub SITL: gain
# 0.1 / 0.2 / 0.4 held 7 / 17 / 58 deg with "E" 0.2 rad/s per gain; 0.7 and 1.0 rolled on at
# 1.8-1.9 rad/s per gain)
SUSTAINED_TURN_RAD = math.pi


def sustained(r: StepResult) -> bool:
    """A rate step that kept turning (past half a revolution, so no balance held it).  Pure."""
    return r.fit.gain_e > 0 and r.turned >= SUSTAINED_TURN_RAD


def _rate_axis(results: list[StepResult], axis: str, pattern: list[dict]) -> dict | None:
    """A rate axis (roll) from its steps both ways: E per gain and tau per direction, the mean
    over the steps that kept rolling (at rest and moving: a vectored frame's thrusters roll it
    the same at the speeds it runs; ``steps`` keeps each fit so a difference shows).  None when
    a direction has no such step (the pattern's sign is wrong, or every gain was too small to
    roll past the righting moment)."""
    stb = [r for r in results if r.test == f"{axis}_starboard" and sustained(r)]
    port = [r for r in results if r.test == f"{axis}_port" and sustained(r)]
    if not stb or not port:
        return None
    doc = _per_direction(stb, port, pattern)
    # R^2 under 0 (the swing about the mean exceeds the rise the fit explains) is written as 0
    doc["fit_r_squared"] = max(0.0, doc["fit_r_squared"])
    moving = [r.surge_gain for r in results if r.surge_gain > 0]
    doc["surge_gain"] = round(moving[0], 4) if moving else 0.0
    doc["steps"] = [{"direction": r.test.split("_")[1], "gain": round(r.input_gain, 4),
                     "surge_gain": round(r.surge_gain, 4), "e_per_gain": round(r.e_per_gain, 4),
                     "tau_s": round(r.fit.time_constant_s, 3), "r_squared": round(r.fit.r_squared, 4),
                     "turned_rad": round(r.turned, 3), "used": int(sustained(r))}
                    for r in results]
    return doc


def _per_direction(stb: list[StepResult], port: list[StepResult], pattern: list[dict], **extra) -> dict:
    """A rate axis's file section: E per gain and tau per direction (the means over that
    direction's steps), its pattern, ``extra`` (yaw's ``by``) and the worst fit's R^2."""
    def mean(rs, f):
        return float(np.mean([f(r) for r in rs]))
    return {"e_positive_per_gain": round(mean(stb, lambda r: r.e_per_gain), 4),
            "tau_positive_s": round(mean(stb, lambda r: r.fit.time_constant_s), 3),
            "e_negative_per_gain": round(mean(port, lambda r: r.e_per_gain), 4),
            "tau_negative_s": round(mean(port, lambda r: r.fit.time_constant_s), 3),
            "pattern": pattern, **extra, "fit_r_squared": round(float(min(r.fit.r_squared for r in stb + port)), 4)}


def write_identified(path: Path, doc: dict) -> None:
    if not math.isfinite(doc["surge"]["tau_positive_s"]):   # checked first: a bad fit writes no file
        raise ValueError("identification failed: non-finite time constant")
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
