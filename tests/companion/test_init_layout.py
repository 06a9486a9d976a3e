"""companion init's layout detection, the skeleton it writes, the step test's sweep and settle
decisions and the surge E curve: the pure parts, from parameter dicts and synthetic data."""
from __future__ import annotations

import math
from dataclasses import dataclass

import pytest
import yaml

from companion.config import ConfigError
from companion.config.identified import parse_identified, parse_layout
from companion.identification import FirstOrderFit
from companion.identify import StepResult, e_curve, identified_from_layout
from companion.layout import LayoutError, detect, relevant_params, skeleton_text
from companion.steptest import LayoutPlan, LayoutStepTest, SeaNoise, choose_gains, gain_for_speed, sweep_gains
from companion.vehicle_model import FirstOrderModel, e_for_rate

ROVER = {"FRAME_CLASS": 2, "FRAME_TYPE": 0, "MOT_THR_MAX": 100, "MOT_THR_MIN": 0, "MOT_SLEWRATE": 100}


def _skeleton(params, vehicle_type="rover", name="boat"):
    lay = detect(params, vehicle_type)
    text = skeleton_text(lay, name, relevant_params(params), "ArduPilot Rover")
    return lay, text, parse_layout(yaml.safe_load(text), "<init>")


def test_rudder_throttle_motorboat_as_the_real_firmware_reports_it():
    lay, text, parsed = _skeleton({**ROVER, "SERVO1_FUNCTION": 26, "SERVO3_FUNCTION": 70})
    assert lay.kind == "rudder_throttle"
    assert [(a.name, a.servo_function, a.servo_channel) for a in parsed.actuators] == [("rudder", 26, 1),
                                                                                       ("throttle", 70, 3)]
    assert [(p.actuator, p.weight) for p in parsed.surge.pattern] == [("throttle", 1.0)]
    assert parsed.yaw.by == "rudder" and [(p.actuator, p.weight) for p in parsed.yaw.pattern] == [("rudder", 1.0)]
    assert text.count("# CHECK") == 2 and len(parsed.check) == 2
    # nothing the user cannot know: no E, no time constant, no hull coefficient
    assert "e_positive" not in text and "tau" not in text and "mass" not in text
    assert "SERVO1_FUNCTION 26" in parsed.source and "MOT_SLEWRATE 100" in parsed.source


def test_differential_thrust_catamaran_steers_by_thrust_difference():
    _, _, parsed = _skeleton({**ROVER, "SERVO1_FUNCTION": 73, "SERVO3_FUNCTION": 74})
    assert parsed.layout == "differential"
    assert [(p.actuator, p.weight) for p in parsed.surge.pattern] == [("main_port", 1.0), ("main_starboard", 1.0)]
    assert [(p.actuator, p.weight) for p in parsed.yaw.pattern] == [("main_port", 1.0), ("main_starboard", -1.0)]
    assert parsed.yaw.by == "differential"


def test_mains_and_a_bow_thruster_on_an_rcin_passthrough():
    _, text, parsed = _skeleton({**ROVER, "SERVO1_FUNCTION": 73, "SERVO3_FUNCTION": 74, "SERVO9_FUNCTION": 54})
    assert parsed.layout == "mains_lateral"
    assert ("bow", 54, 9) in [(a.name, a.servo_function, a.servo_channel) for a in parsed.actuators]
    assert parsed.yaw.by == "lateral" and [(p.actuator, p.weight) for p in parsed.yaw.pattern] == [("bow", 1.0)]
    assert "which thruster this RC passthrough output is" in text
    assert any("SERVO9 (RCIN4) is taken as the bow thruster" in c for c in parsed.check)


def test_ardusub_vectored_frame_is_driven_by_its_forward_and_roll_axes():
    params = {"FRAME_CONFIG": 1, **{f"SERVO{i}_FUNCTION": 32 + i for i in range(1, 7)}, "MOT_3_DIRECTION": -1}
    _, _, parsed = _skeleton(params, "sub", "bluerov")
    assert parsed.frame == "sub" and parsed.layout == "vectored"
    # ArduSub's mixer owns Motor1-6; the companion drives the pilot's forward (Motor1 -> ch5) and
    # roll (Motor2 -> ch2) axes, as its rc-override backend maps them
    assert [(a.name, a.servo_function, a.servo_channel) for a in parsed.actuators] == [("forward", 33, 1),
                                                                                       ("roll", 34, 2)]
    assert [(p.actuator, p.weight) for p in parsed.surge.pattern] == [("forward", 1.0)]
    assert [(p.actuator, p.weight) for p in parsed.roll.pattern] == [("roll", 1.0)]
    assert "MOT_n_DIRECTION is -1 for motor(s) 3" in parsed.source and parsed.yaw is None


@pytest.mark.parametrize("params, vehicle_type, words", [
    ({"FRAME_CLASS": 1, "SERVO3_FUNCTION": 70}, "rover", "FRAME_CLASS is 1 (Rover), not 2 (Boat): param set FRAME_CLASS 2"),
    ({**ROVER, "SERVO1_FUNCTION": 26}, "rover", "no output drives the boat ahead (SERVOn_FUNCTION found: SERVO1 "
                                                "GroundSteering): set Throttle 70"),
    ({"FRAME_CONFIG": 1, **{f"SERVO{i}_FUNCTION": 32 + i for i in range(1, 5)}}, "sub",
     "no SERVOn_FUNCTION is Motor5 (37): param set SERVO5_FUNCTION 37"),
    ({"FRAME_CONFIG": 2}, "sub", "FRAME_CONFIG is 2 (Vectored_6DOF)"),
    ({}, "rover", "no FRAME_CLASS"),
])
def test_layouts_init_does_not_know_are_refused_in_one_line_with_the_fix(params, vehicle_type, words):
    with pytest.raises(LayoutError) as exc:
        detect(params, vehicle_type)
    assert words in str(exc.value) and "\n" not in str(exc.value)


def test_a_skeleton_is_not_a_file_to_run_on():
    _, text, _ = _skeleton({**ROVER, "SERVO1_FUNCTION": 26, "SERVO3_FUNCTION": 70})
    with pytest.raises(ConfigError) as exc:
        parse_identified(yaml.safe_load(text), "boat.yaml")
    assert "run companion steptest and companion identify on it first" in str(exc.value)


def test_sweep_doubles_from_5_us_and_chooses_the_gains_of_the_speeds_of_interest():
    assert sweep_gains(0.5) == (0.0125, 0.025, 0.05, 0.1, 0.2, 0.4, 0.5)
    # the real motorboat's sweep (8x, firmware SITL): 2 m/s lies at 0.05, 3 m/s between 0.1 and 0.2
    pts = [(0.0125, 0.73), (0.025, 0.98), (0.05, 1.96), (0.1, 2.81), (0.2, 3.87)]
    assert gain_for_speed(pts, 1.96) == pytest.approx(0.05)
    # speed^2 linear in gain between the stairs: 3 m/s = 0.1 + (9 - 2.81^2) / (3.87^2 - 2.81^2) * 0.1
    assert gain_for_speed(pts, 3.0) == pytest.approx(0.1 + (9 - 2.81 ** 2) / (3.87 ** 2 - 2.81 ** 2) * 0.1)
    assert gain_for_speed(pts, 0.365) == pytest.approx(0.0125 * 0.25)    # sqrt law below the first stair
    assert gain_for_speed(pts, 5.0) is None
    assert choose_gains(pts, (1.0, 2.0, 3.0), 0.5) == (0.0253, 0.052, 0.1156)
    # a speed never reached takes the top tested gain; gains within 10 % merge
    assert choose_gains([(0.1, 0.5), (0.5, 1.2)], (1.5, 2.0), 0.5) == (0.5,)


def test_a_sweep_stair_lasts_until_its_speed_is_steady():
    from companion.steptest import sweep_stair_steady
    assert sweep_stair_steady([1.0] * 10, [1.029] * 10) and not sweep_stair_steady([1.0] * 10, [1.04] * 10)
    assert sweep_stair_steady([0.0] * 10, [0.019] * 10)       # 0.02 m/s floor near rest (a T200's dead band)
    # a 10 s drive 8 s into a stair still gains 0.08 of its speed per 2 s: the stair goes on
    u = lambda t: 1.0 - math.exp(-t / 10.0)  # noqa: E731
    assert not sweep_stair_steady([u(5 + k / 10) for k in range(20)], [u(7 + k / 10) for k in range(20)])
    assert sweep_stair_steady([u(26 + k / 10) for k in range(20)], [u(28 + k / 10) for k in range(20)])


def test_settle_is_judged_against_the_sea_at_rest_with_a_floor():
    calm = SeaNoise.from_rest([0.0] * 50, [0.0] * 50)
    assert (calm.surge_limit_m_s, calm.yaw_rate_limit_rad_s) == (0.03, 0.01)
    # in wind the boat at rest drifts 0.2 +- 0.05 m/s: rest is within 0.2 + 3 x 0.05
    windy = SeaNoise.from_rest([0.15, 0.25] * 25, [0.0] * 50)
    assert windy.surge_limit_m_s == pytest.approx(0.35)
    assert windy.quiet([0.3] * 10, [0.0] * 10) and not windy.quiet([0.4] * 10, [0.0] * 10)
    assert calm.quiet([0.09] * 10, [0.0] * 10, surge_floor_m_s=0.1)   # 5 % of a 2 m/s step


@dataclass
class _Nav:
    surge_m_s: float = 0.0
    yaw_rate_rad_s: float = 0.0
    roll_rate_rad_s: float = 0.0


class _FirstOrderBoat:
    """u_ss = 9 sqrt(g) m/s (2 m/s at g = 0.049), tau 1 s (or ``tau_s``); yaw rate 2 g u / 2 m/s, tau 0.1 s."""
    def __init__(self, tau_s: float = 1.0):
        self.u = self.r = 0.0
        self.tau_s = tau_s

    def step(self, surge_g: float, yaw_g: float, dt: float):
        u_ss = 9.0 * math.sqrt(max(0.0, surge_g))
        self.u += (u_ss - self.u) * dt / self.tau_s
        self.r += (2.0 * yaw_g * self.u / 2.0 - self.r) * dt / 0.1


def _run(pipe, layout, seconds=600.0, dt=0.05, tau_s=1.0):
    boat, names, t, seen = _FirstOrderBoat(tau_s), [a.name for a in layout.actuators], 0.0, []
    while t < seconds and not pipe.progress.done:
        sp, pwm, _ = pipe.tick(_Nav(boat.u, boat.r), t, dt)
        gains = {n: (p - 1500.0) / 400.0 for n, p in zip(names, pwm)}
        boat.step(gains["throttle"], gains["rudder"], dt)
        if not seen or seen[-1][1] != sp.step_name:
            seen.append((round(t, 2), sp.step_name, round(boat.u, 2)))
        seen[-1] = (*seen[-1][:2], round(boat.u, 3))   # the speed at the segment's end
        t += dt
    return t, seen


def test_rudder_boat_step_test_sweeps_then_tests_the_chosen_speeds_and_yaws_at_cruise():
    _, _, layout = _skeleton({**ROVER, "SERVO1_FUNCTION": 26, "SERVO3_FUNCTION": 70})
    pipe = LayoutStepTest(layout, LayoutPlan())
    t, seen = _run(pipe, layout)
    assert pipe.progress.done
    names = [n for _, n, _ in seen]
    # the sweep stopped at the first stair past 1.2 x 3 m/s: 9 sqrt(0.2) = 4.0 m/s
    assert [n for n in names if n.startswith("sweep")] == [f"sweep {g:.4f}" for g in (0.0125, 0.025, 0.05, 0.1, 0.2)]
    assert [n for n in names if n.startswith("surge")] == [f"surge {g:.4f}" for g in pipe.surge_gains]
    for g, v in zip(pipe.surge_gains, (1.0, 2.0, 3.0)):  # stairs of 8 s at tau 1 s: each within 2 %
        assert 9.0 * math.sqrt(g) == pytest.approx(v, rel=0.02)
    c = pipe.cruise_gain
    assert [n for n in names if n.startswith("yaw")] == [f"yaw{s} {g:.4f} at {c:.4f}" for g in (0.2, 0.4) for s in "+-"]
    assert pipe.surge_gains[1] == c
    assert t < 350.0   # settles end at rest (5 % of the last speed) long before their 20 s bounds


def test_a_slow_drive_gets_surge_steps_until_steady_and_settles_as_long():
    """tau 10 s (the mu_asv's lagged drive): each surge step runs until its speed is steady (the
    windows grow with the step: ~3.4 tau, 97 % of the way), not for a fixed 20 s (86 %), and the
    settle after it waits as long for the boat to come back to rest."""
    _, _, layout = _skeleton({**ROVER, "SERVO1_FUNCTION": 26, "SERVO3_FUNCTION": 70})
    pipe = LayoutStepTest(layout, LayoutPlan())
    t, seen = _run(pipe, layout, seconds=3000.0, tau_s=10.0)
    assert pipe.progress.done
    ends = {n: (t0, u) for t0, n, u in seen}
    order = [n for _, n, _ in seen]
    for g in pipe.surge_gains:
        name = f"surge {g:.4f}"
        i = order.index(name)
        start, u_end = ends[name]
        length = seen[i + 1][0] - start
        assert 30.0 <= length <= LayoutPlan.surge_max_s, (name, length)
        assert u_end >= 0.95 * 9.0 * math.sqrt(g), (name, u_end)
        settle_len = seen[i + 2][0] - seen[i + 1][0]
        assert settle_len >= min(length, LayoutPlan.settle_long_s) - 0.1 or seen[i + 1][2] <= 0.05 * u_end


def test_e_curve_from_steps_and_the_model_reads_it_at_the_set_point_speed():
    def res(g, v_m_s, tau):  # a surge step's fit: E in mm/s
        return StepResult("surge", g, FirstOrderFit(v_m_s * 1000.0, tau, 0.0, 1.0, 0.0))
    results = [res(0.0521, 2.02, 1.5), res(0.0253, 1.43, 2.0), res(0.1154, 3.02, 1.1), res(0.0521, 2.0, 1.5)]
    curve = e_curve(results)
    assert [p["gain"] for p in curve] == [0.0253, 0.0521, 0.1154]
    assert [p["e_per_gain"] for p in curve] == [round(1.43 / 0.0253, 4), round(2.01 / 0.0521, 4), round(3.02 / 0.1154, 4)]
    assert [p["tau_s"] for p in curve] == [2.0, 1.5, 1.1]
    _, _, layout = _skeleton({**ROVER, "SERVO1_FUNCTION": 26, "SERVO3_FUNCTION": 70})
    rate = lambda g, e: StepResult("yaw_starboard" if e > 0 else "yaw_port", g,  # noqa: E731
                                   FirstOrderFit(abs(e), 0.11, 0.0, 0.9, 0.0), 0.0521)
    doc = identified_from_layout(layout, results + [rate(0.2, 0.37), rate(0.2, -0.38)])
    ident = parse_identified(yaml.safe_load(yaml.safe_dump(doc)), "<identify>")   # the file format reads back
    assert ident.yaw.by == "rudder" and ident.yaw.surge_gain == 0.0521
    assert ident.yaw.e_positive_per_gain == pytest.approx(1.85) and ident.yaw.e_negative_per_gain == pytest.approx(1.9)
    model = FirstOrderModel(ident)
    # at each tested speed the feed-forward speed / E is the tested gain
    for g, v in ((0.0253, 1.43), (0.0521, 2.01), (0.1154, 3.02)):
        e, tau = model.gain_and_tau("surge", v)
        assert v / e == pytest.approx(g, rel=1e-3)
    # tau too is the step's at that gain (a quadratic-drag drive is quicker faster), and between the gains linear in gain
    assert model.gain_and_tau("surge", 2.01)[1] == pytest.approx(1.5, abs=1e-4)
    assert model.gain_and_tau("surge", 1.43)[1] == pytest.approx(2.0, abs=1e-4)
    assert model.gain_and_tau("surge", 2.5)[1] == pytest.approx(1.5 + (2.5 / e_for_rate(
        tuple((p.gain, p.e_per_gain) for p in ident.surge.e_curve), 2.5) - 0.0521) / (0.1154 - 0.0521) * (1.1 - 1.5))
    # astern has no curve: the mean E; one average would put 2 m/s at 2 / 45.4 = 0.044, not 0.052
    assert model.gain_and_tau("surge", -1.0)[0] == ident.surge.e_negative_per_gain


def test_e_for_rate_interpolates_speed_in_gain_and_holds_beyond_the_curve():
    curve = ((0.0125, 80.0), (0.05, 40.0), (0.5, 11.8))     # 1, 2, 5.9 m/s
    assert 1.5 / e_for_rate(curve, 1.5) == pytest.approx(0.0125 + 0.5 * 0.0375)
    assert e_for_rate(curve, 0.5) == 160.0                   # below: sqrt law, capped at 2 x the first E
    assert e_for_rate(curve, 7.0) == 11.8


def test_a_file_without_a_curve_reads_as_before():
    from companion.config.identified import load_identified
    ident = load_identified("params/vehicles/mu_asv_identified.yaml")
    assert ident.surge.e_curve == () and FirstOrderModel(ident).gain_and_tau("surge", 1.0) == (1.920, 10.22)


def _cli(*args):
    import subprocess
    import sys
    return subprocess.run([sys.executable, "-m", "companion.cli", *args], capture_output=True, text=True, timeout=60)


def test_init_failures_are_one_line_with_the_exit_status_of_the_rest_of_the_cli(tmp_path):
    exists = tmp_path / "boat.yaml"
    exists.write_text("x")
    r = _cli("init", "--connect", "tcp:127.0.0.1:1", "--out", str(exists))
    assert r.returncode == 2 and r.stderr == f"companion init: --out {exists} exists: give another path, or --force " \
                                             f"to overwrite it\n"
    r = _cli("init", "--connect", "tcp:127.0.0.1:1", "--out", str(tmp_path / "new.yaml"))
    assert r.returncode == 3 and r.stderr == "companion init: refused: cannot open tcp:127.0.0.1:1: Connection refused\n"
    assert not (tmp_path / "new.yaml").exists()
    # a skeleton is refused by run (exit 2), naming what to do first
    _, text, _ = _skeleton({**ROVER, "SERVO1_FUNCTION": 26, "SERVO3_FUNCTION": 70})
    (tmp_path / "init.yaml").write_text(text)
    r = _cli("run", "--connect", "tcp:127.0.0.1:1", "--vehicle", str(tmp_path / "init.yaml"), "--controller",
             "motorboat_identified")
    assert r.returncode == 2 and "run companion steptest and companion identify on it first" in r.stderr
    assert r.stderr.count("\n") == 1


def test_a_rudders_e_and_tau_scale_with_speed_as_nomotos_model():
    """Identified at cruise (2.01 m/s, surge gain 0.0521): at 1 m/s the rudder turns the boat half
    as fast and answers twice as slowly; at 4 m/s twice as fast (the ratio's top); at rest a
    quarter (its floor).  A bow thruster or differential thrust keeps its identified E."""
    results = [StepResult("surge", g, FirstOrderFit(v * 1000.0, tau, 0.0, 1.0, 0.0))
               for g, v, tau in ((0.0253, 1.43, 2.0), (0.0521, 2.01, 1.5), (0.1154, 3.02, 1.1))]
    rate = lambda e: StepResult("yaw_starboard" if e > 0 else "yaw_port", 0.2,  # noqa: E731
                                FirstOrderFit(abs(e), 0.2, 0.0, 0.9, 0.0), 0.0521)
    _, _, rudder = _skeleton({**ROVER, "SERVO1_FUNCTION": 26, "SERVO3_FUNCTION": 70})
    doc = identified_from_layout(rudder, results + [rate(0.4), rate(-0.4)])
    model = FirstOrderModel(parse_identified(yaml.safe_load(yaml.safe_dump(doc)), "<identify>"))
    e0, tau0 = model.gain_and_tau("yaw", 1.0)
    # (E per gain is written rounded to 4 decimals: 2.01 m/s reads back as 2.00999)
    assert model.yaw_gain_and_tau(1.0, 2.01) == pytest.approx((e0, tau0), rel=1e-4)
    assert model.yaw_gain_and_tau(1.0, 1.005) == pytest.approx((e0 / 2, tau0 * 2), rel=1e-4)
    assert model.yaw_gain_and_tau(1.0, 8.0) == pytest.approx((e0 * 2, tau0 / 2), rel=1e-4)
    assert model.yaw_gain_and_tau(1.0, 0.0) == pytest.approx((e0 / 4, tau0 * 4), rel=1e-4)
    doc["yaw"]["by"] = "lateral"
    bow = FirstOrderModel(parse_identified(yaml.safe_load(yaml.safe_dump(doc)), "<identify>"))
    assert bow.yaw_gain_and_tau(1.0, 0.5) == bow.gain_and_tau("yaw", 1.0)
