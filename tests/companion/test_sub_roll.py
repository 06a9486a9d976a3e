"""ArduSub's roll axis from the init file alone (issue 11 items 3-4), on simulated time without
the firmware: the step test's roll segments, the roll-rate identification, and the identified
surge-roll loop with the roll E and tau wrong by a factor of two / +-50 %.

The bundled SITL has no vectored sub to play (its sub is seed 000's two-actuator AUV, with no
FRAME_CONFIG and no Motor1..6, which ``companion init`` refuses), so the plant here is a
stand-in with what the real ArduSub SITL showed (tests/companion/runtime/
test_real_firmware_sub_identified.py): in MANUAL the pilot's roll axis is a roll moment; a
righting moment holds small gains at an angle (0.1 / 0.2 / 0.4: 7 / 17 / 58 deg) and larger
ones roll on (0.7 / 1.0: ~1.3 / ~1.9 rad/s, the rate swinging with the angle); the rate answers
in ~0.05 s; surge ~0.5 m/s at gain 0.18 with tau ~0.5 s."""
from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import pytest
import yaml

from companion.config.controller import load_controller
from companion.config.identified import parse_identified
from companion.config.mission import load_mission
from companion.identify import identified_from_layout, identify_log, sustained
from companion.estimation import NavEstimate
from companion.pipeline import Pipeline, check_files
from companion.steptest import SUB_CRUISE_M_S, SUB_SPEEDS_M_S, LayoutPlan, LayoutStepTest
from tests.companion.test_init_layout import _skeleton

CONTROLLERS = Path(__file__).resolve().parents[2] / "params" / "controllers"
SUB = {"FRAME_CONFIG": 1, **{f"SERVO{i}_FUNCTION": 32 + i for i in range(1, 7)}}
E_ROLL_RAD_S, TAU_ROLL_S, RIGHTING_RAD_S = 1.85, 0.05, 0.8   # righting: the rate it takes away at 90 deg


class _Sub:
    """Roll: p_dot = (E g - p - W sin(phi)) / tau (a fast first-order rate lag with a righting
    moment); surge: u_ss = 1.2 sqrt(g), tau 0.5 s.  One tick of command delay."""

    def __init__(self):
        self.u = self.p = self.phi = 0.0
        self.pending = (0.0, 0.0)

    def step(self, surge_g: float, roll_g: float, dt: float) -> None:
        sg, rg = self.pending
        self.pending = (surge_g, roll_g)
        u_ss = math.copysign(1.2 * math.sqrt(abs(sg)), sg)
        self.u += (u_ss - self.u) * dt / 0.5
        n = 10   # the roll lag is faster than a tick: sub-steps
        for _ in range(n):
            self.p += (E_ROLL_RAD_S * rg - self.p - RIGHTING_RAD_S * math.sin(self.phi)) * (dt / n) / TAU_ROLL_S
            self.phi += self.p * dt / n

    def nav(self) -> NavEstimate:
        return NavEstimate(x=(0.0, 0.0, self.u, 0.0), heading_rad=0.0, roll_rad=self.phi, roll_rate_rad_s=self.p)


def _gains(pwm, names):
    return {n: (p - 1500.0) / 400.0 for n, p in zip(names, pwm)}


@dataclass
class _Row:
    t: float
    step: str
    north: float
    p: float


def _step_test(tmp_path, roll_gains=(0.4, 0.7, 1.0)):
    _, _, layout = _skeleton(SUB, "sub", name="sub")
    pipe = LayoutStepTest(layout, LayoutPlan(speeds_m_s=SUB_SPEEDS_M_S, cruise_m_s=SUB_CRUISE_M_S,
                                             roll_gains=roll_gains))
    sub, names, t, dt, north, rows = _Sub(), [a.name for a in layout.actuators], 0.0, 0.02, 0.0, []
    while t < 2000.0 and not pipe.progress.done:
        sp, pwm, _ = pipe.tick(sub.nav(), t, dt)
        rows.append(_Row(t, sp.step_name, north, sub.p))
        g = _gains(pwm, names)
        sub.step(g["forward"], g["roll"], dt)
        north += sub.u * dt
        t += dt
    csv_path = tmp_path / "companion.csv"
    with open(csv_path, "w", newline="") as f:   # the columns identify reads
        w = csv.writer(f)
        w.writerow(["t_s", "step", "north_m", "east_m", "yaw_rate_rad_s", "roll_rate_rad_s"])
        for r in rows:
            w.writerow([f"{r.t:.3f}", r.step, f"{r.north:.5f}", "0", "0", f"{r.p:.6f}"])
    return layout, pipe, rows, csv_path


def _starts(rows):
    return [r.t for k, r in enumerate(rows) if k == 0 or rows[k - 1].step != r.step]


def _segments(rows):
    out = []
    for r in rows:
        if not out or out[-1][0] != r.step:
            out.append([r.step, r.t, r.t])
        out[-1][2] = r.t
    return [(n, t1 - t0) for n, t0, t1 in out]


def test_sub_step_test_rolls_both_ways_at_rest_and_at_cruise_and_settles_on_a_quiet_roll_rate(tmp_path):
    layout, pipe, rows, _ = _step_test(tmp_path)
    assert pipe.progress.done
    segs = _segments(rows)
    names = [n for n, _ in segs]
    c = pipe.cruise_gain
    assert 0.45 <= 1.2 * math.sqrt(c) <= 0.55          # the sweep found 0.5 m/s, the sub's cruise
    rolls = [n for n in names if n.startswith("roll")]
    assert rolls == ([f"roll{s} {g:.4f}" for g in (0.4, 0.7, 1.0) for s in "+-"]
                     + [f"roll{s} {g:.4f} at {c:.4f}" for g in (0.4, 0.7, 1.0) for s in "+-"])
    ends = [t0 + length for (_, length), t0 in zip(segs, _starts(rows))]
    for i, (n, length) in enumerate(segs):
        if n.startswith("roll") and " at " not in n:
            assert length == pytest.approx(LayoutPlan.roll_s, abs=0.05)
            settle, settle_s = segs[i + 1]
            # over once the roll RATE is quiet (a roll left near inverted rights itself slowly off
            # that unstable balance), not at the 20 s bound
            assert settle == "settle" and LayoutPlan.settle_min_s - 0.05 <= settle_s < 15.0, (n, settle_s)
            end = next(r for r in reversed(rows) if r.t <= ends[i + 1])
            assert abs(end.p) < 0.01, (n, end)
        if " at " in n:
            assert segs[i - 1][0] == f"cruise {c:.4f}"


def test_roll_rate_identified_per_direction_from_the_steps_that_kept_rolling(tmp_path):
    layout, _, _, csv_path = _step_test(tmp_path)
    results = identify_log(csv_path)
    roll = [r for r in results if r.test.startswith("roll")]
    assert len(roll) == 12
    # 0.4 x 1.85 = 0.74 rad/s < the 0.8 righting: held at asin(0.74 / 0.8) = 68 deg, no rate to identify
    assert sorted({r.input_gain for r in roll if not sustained(r)}) == [0.4]
    doc = identified_from_layout(layout, results)
    v = parse_identified(yaml.safe_load(yaml.safe_dump(doc)), "<identify>")   # the file format reads back
    assert [(p.actuator, p.weight) for p in v.roll.pattern] == [("roll", 1.0)]
    assert [s.used for s in v.roll.steps].count(0) == 4
    # the mean rate over a revolution is sqrt((E g)^2 - W^2) < E g (the righting moment slows one
    # half of the turn more than it speeds the other): 1.59 and 1.65 per gain at 0.7 and 1.0, E
    # 12 % under the plant's, well within what the loop is robust to (x0.5 .. x2 below)
    for e in (v.roll.e_positive_per_gain, v.roll.e_negative_per_gain):
        assert 0.75 * E_ROLL_RAD_S <= e <= E_ROLL_RAD_S
    for tau in (v.roll.tau_positive_s, v.roll.tau_negative_s):
        assert 0.01 <= tau <= 0.2
    assert "not used" in v.source


def _identified_sub(e_roll: float, tau_roll: float):
    doc = {"name": "sub_identified", "frame": "sub", "model": "first_order", "layout": "vectored",
           "actuators": [{"name": "forward", "servo_function": 33}, {"name": "roll", "servo_function": 34}],
           "surge": {"e_positive_per_gain": 2.9, "tau_positive_s": 0.5, "e_negative_per_gain": 2.9,
                     "tau_negative_s": 0.5, "pattern": [{"actuator": "forward", "weight": 1.0}],
                     "e_curve": [{"gain": 0.05, "e_per_gain": 5.37, "tau_s": 0.5},
                                 {"gain": 0.17, "e_per_gain": 2.91, "tau_s": 0.5},
                                 {"gain": 0.39, "e_per_gain": 1.92, "tau_s": 0.5}]},
           "roll": {"e_positive_per_gain": e_roll, "tau_positive_s": tau_roll, "e_negative_per_gain": e_roll,
                    "tau_negative_s": tau_roll, "pattern": [{"actuator": "roll", "weight": 1.0}]}}
    return parse_identified(doc, "<test>")


def _surge_roll(vehicle, controller="identified_surge_roll"):
    cfg, mission = load_controller(controller), load_mission("default_surge-roll")
    check_files(vehicle, cfg, mission)
    pipe, sub, t, dt, log = Pipeline(vehicle, cfg, mission), _Sub(), 0.0, 0.02, []
    names = [a.name for a in vehicle.actuators]
    while t < 86.0:
        sp, pwm, _ = pipe.tick(sub.nav(), t, dt)
        g = _gains(pwm, names)
        sub.step(g["forward"], g["roll"], dt)
        log.append((t, sp.step_name, sub.u, sub.p))
        t += dt

    def half(name, i):
        rows = [r for r in log if r[1] == name]
        t0, t1 = rows[0][0], rows[-1][0]
        tail = [r[i] for r in rows if r[0] >= 0.5 * (t0 + t1)]
        return sum(tail) / len(tail)
    return half("surge step", 2), math.degrees(half("roll 10 deg/s", 3)), math.degrees(half("roll stop", 3))


@pytest.mark.parametrize("e_scale,tau_scale", [(1.0, 1.0), (0.5, 1.0), (2.0, 1.0), (1.0, 0.5), (1.0, 1.5),
                                               (0.5, 1.5), (2.0, 0.5)])
def test_identified_surge_roll_meets_the_issue_with_roll_e_and_tau_wrong(e_scale, tau_scale):
    """Issue 11: surge 0.5 m/s within 3 %, roll rate 10 deg/s within 10 %, and it stops; item 4:
    with the file's roll E halved or doubled and tau +-50 % (the law feeds no measured rate back
    through 1/E; the switching gain has a floor when E is overestimated)."""
    surge, roll, stopped = _surge_roll(_identified_sub(E_ROLL_RAD_S * e_scale, TAU_ROLL_S * tau_scale))
    assert abs(surge - 0.5) <= 0.03 * 0.5, surge
    assert abs(roll - 10.0) <= 1.0, roll
    assert abs(stopped) <= 1.0, stopped


def test_the_seed_law_on_the_same_plant_runs_away_with_roll_e_halved(tmp_path):
    """What the dob law is for: seed 000 eq. (26)'s law (the measured rate fed back through 1/E)
    on the identified model, E halved, keeps rolling at ~96 deg/s through the stop (issue 11's
    ArduSub run: 50 deg/s for a 10 deg/s set-point)."""
    doc = yaml.safe_load((CONTROLLERS / "identified_surge_roll.yaml").read_text())
    doc.update(name="seed_roll")
    doc["roll_rate"]["law"] = "seed"
    path = tmp_path / "seed_roll.yaml"
    path.write_text(yaml.safe_dump(doc))
    _, roll, stopped = _surge_roll(_identified_sub(0.5 * E_ROLL_RAD_S, TAU_ROLL_S), str(path))
    assert roll > 50.0 and stopped > 50.0, (roll, stopped)
