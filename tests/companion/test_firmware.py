"""The pure firmware decisions: GCS sysid name, outputs by servo function, rate fallback, EKF readiness."""
import pytest

from companion.firmware import (ActuatorSpec, NavReadiness, OutputPath, RateOutcome, bind_outputs, decide_loop_rate,
                                decide_served_rate, ekf_uses_gps, missing_params_message, not_ready_reasons, rate_candidates_hz,
                                resolve_gcs_sysid)

RUDDER, THROTTLE = ActuatorSpec("rudder", 26), ActuatorSpec("throttle", 70)


def _servos(**kw):
    out = {n: 0 for n in range(1, 17)}
    out.update({int(k[1:]): v for k, v in kw.items()})
    return out


def test_gcs_sysid_from_whichever_name_exists():
    g = resolve_gcs_sysid({"MAV_GCS_SYSID": 255.0, "SYSID_MYGCS": 1.0})  # both: the newer name
    assert (g.param, g.value) == ("MAV_GCS_SYSID", 255)
    g = resolve_gcs_sysid({"SYSID_MYGCS": 200.0})
    assert (g.param, g.value) == ("SYSID_MYGCS", 200)
    assert resolve_gcs_sysid({"RC_OVERRIDE_TIME": 3.0}) is None


def test_missing_parameter_is_not_called_silence():
    msg = missing_params_message(["SERVO9_FUNCTION"], answered_any=True, requests_each=4)
    assert "has no parameter SERVO9_FUNCTION" in msg and "did not answer" not in msg
    assert "did not answer any" in missing_params_message(["X"], answered_any=False, requests_each=4)


def test_rudder_and_throttle_bound_by_function_not_position():
    r = bind_outputs([RUDDER, THROTTLE], _servos(s1=26, s3=70), OutputPath.RC_OVERRIDE)
    assert r.problems == () and r.binding.channels == (1, 3) and r.binding.functions == (26, 70)
    # the file's order does not matter
    r = bind_outputs([THROTTLE, RUDDER], _servos(s1=26, s3=70), OutputPath.RC_OVERRIDE)
    assert r.binding.channels == (3, 1)


def test_mismatch_names_the_exact_parameter():
    r = bind_outputs([RUDDER, THROTTLE], _servos(s3=70), OutputPath.RC_OVERRIDE)
    assert r.binding is None
    assert r.problems == ("SERVO1_FUNCTION is 0, the vehicle file's rudder needs 26 (GroundSteering): "
                          "param set SERVO1_FUNCTION 26",)
    # Rover's default output taken by something else: the first free one is proposed
    r = bind_outputs([THROTTLE], _servos(s3=33), OutputPath.RC_OVERRIDE)
    assert r.problems == ("SERVO1_FUNCTION is 0, the vehicle file's throttle needs 70 (Throttle): "
                          "param set SERVO1_FUNCTION 70",)
    # the file's own servo_channel wins when it is free
    r = bind_outputs([ActuatorSpec("rudder", 26, servo_channel=5)], _servos(), OutputPath.RC_OVERRIDE)
    assert "param set SERVO5_FUNCTION 26" in r.problems[0]


def test_skid_steer_file_on_a_rudder_boat_proposes_rovers_own_outputs():
    specs = [ActuatorSpec("left", 73), ActuatorSpec("right", 74)]
    r = bind_outputs(specs, _servos(s1=26, s3=70), OutputPath.RC_OVERRIDE)
    assert r.problems == ("SERVO1_FUNCTION is 26 (GroundSteering), the vehicle file's left needs 73 (ThrottleLeft): "
                          "param set SERVO1_FUNCTION 73",
                          "SERVO3_FUNCTION is 70 (Throttle), the vehicle file's right needs 74 (ThrottleRight): "
                          "param set SERVO3_FUNCTION 74")
    # an output the file does use is never proposed for something else
    r = bind_outputs([RUDDER, ActuatorSpec("left", 73)], _servos(s1=26, s3=70), OutputPath.RC_OVERRIDE)
    assert r.problems == ("SERVO2_FUNCTION is 0, the vehicle file's left needs 73 (ThrottleLeft): "
                          "param set SERVO2_FUNCTION 73",)


def test_two_actuators_of_one_function_take_successive_outputs():
    specs = [ActuatorSpec("m1", 33), ActuatorSpec("m1b", 33)]
    assert bind_outputs(specs, _servos(s2=33, s5=33), OutputPath.RC_OVERRIDE).binding.channels == (2, 5)
    r = bind_outputs(specs, _servos(s2=33), OutputPath.RC_OVERRIDE)
    assert r.problems == ("SERVO1_FUNCTION is 0, the vehicle file's m1b needs 33 (Motor1): param set SERVO1_FUNCTION 33",)


def test_skid_steer_bow_passthrough_and_function_zero():
    specs = [ActuatorSpec("port", 73), ActuatorSpec("stbd", 74), ActuatorSpec("bow", 54)]
    assert bind_outputs(specs, _servos(s1=73, s2=74, s3=54), OutputPath.RC_OVERRIDE).binding.channels == (1, 2, 3)
    r = bind_outputs([ActuatorSpec("x", 0)], _servos(), OutputPath.RC_OVERRIDE)
    assert "has no servo_function" in r.problems[0]
    r = bind_outputs([ActuatorSpec("port", 73)], _servos(s1=73), OutputPath.RC_PASSTHROUGH)
    assert "51..66" in r.problems[0] and "ThrottleLeft" in r.problems[0]


def test_servo_output_needs_an_unassigned_numbered_output():
    assert bind_outputs([ActuatorSpec("a", 73, 4)], _servos(), OutputPath.SERVO).binding.channels == (4,)
    r = bind_outputs([ActuatorSpec("a", 73, 4)], _servos(s4=73), OutputPath.SERVO)
    assert "param set SERVO4_FUNCTION 0" in r.problems[0]
    assert "servo_channel" in bind_outputs([ActuatorSpec("a", 73)], _servos(), OutputPath.SERVO).problems[0]


def test_rate_ladder_and_loop_rate_decision():
    assert rate_candidates_hz(50.0) == (50.0, 40.0, 25.0, 20.0, 10.0)
    assert rate_candidates_hz(100.0)[:3] == (100.0, 50.0, 40.0)
    assert rate_candidates_hz(30.0) == (30.0, 25.0, 20.0, 10.0)
    d = decide_loop_rate(50.0, 50.0, explicit=True)
    assert (d.outcome, d.loop_hz) == (RateOutcome.AS_WANTED, 50.0)
    d = decide_loop_rate(50.0, 40.0, explicit=False)
    assert (d.outcome, d.loop_hz) == (RateOutcome.FOLLOWED, 40.0)
    d = decide_loop_rate(50.0, 40.0, explicit=True)
    assert d.outcome is RateOutcome.REFUSED and "--rate 40" in d.message and "set SCHED_LOOP_RATE" in d.message
    d = decide_loop_rate(50.0, None, explicit=False)
    assert d.outcome is RateOutcome.REFUSED and "SCHED_LOOP_RATE to at least 62.5" in d.message


def test_loop_follows_what_is_served_not_what_was_accepted():
    assert decide_served_rate(40.0, 39.3, explicit=True).outcome is RateOutcome.AS_WANTED  # the real Rover
    d = decide_served_rate(50.0, 23.0, explicit=False)   # e.g. a 57600 baud radio
    assert (d.outcome, d.loop_hz) == (RateOutcome.FOLLOWED, 25.0)
    d = decide_served_rate(50.0, 23.0, explicit=True)
    assert d.outcome is RateOutcome.REFUSED and d.message.endswith("run with --rate 25")
    d = decide_served_rate(50.0, 7.0, explicit=False)
    assert d.outcome is RateOutcome.REFUSED and "fewer than 10 Hz" in d.message and "SERIALn_BAUD" in d.message


@pytest.mark.parametrize("flags,uses", [(0xA7, False), (0x33F, True), (0x33F | 0x8000, False), (0x400 | 0x13, False)])
def test_ekf_uses_gps_on_the_real_rovers_flags(flags, uses):
    assert ekf_uses_gps(flags) is uses


def test_nav_readiness_reasons():
    assert not_ready_reasons(NavReadiness(0x33F, 3, True)) == ()
    assert not_ready_reasons(NavReadiness(None, 3, None)) == ()  # an autopilot without EKF_STATUS_REPORT
    r = not_ready_reasons(NavReadiness(0xA7, 3, False))
    assert r == ("EKF not using GPS (EKF_STATUS_REPORT flags 0xa7)", "the autopilot's pre-arm checks fail (see its STATUSTEXT)")
    assert not_ready_reasons(NavReadiness(0x33F, 1, None)) == ("GPS fix 1 (needs 3D, 3)",)


def test_every_shipped_vehicle_binds_on_the_bundled_sitl():
    """The vehicle files' servo_function fields against the SERVOn_FUNCTION the bundled SITL sets up."""
    from companion.cli import load_vehicle_any
    from companion.config.vehicle import VEHICLE_DIR, load_vehicle
    from sitl.autopilot.params import actuator_channels, default_params
    from sitl.autopilot.profiles import profile_for_frame
    checked = []
    for path in sorted(VEHICLE_DIR.glob("*.yaml")):
        v = load_vehicle_any(path)
        physical = load_vehicle(path.stem.replace("_identified", ""))  # what the SITL simulates for it
        params = default_params(physical, profile_for_frame(physical.frame))
        servos = {n: int(params[f"SERVO{n}_FUNCTION"]) for n in range(1, 17)}
        r = bind_outputs([ActuatorSpec(a.name, a.servo_function) for a in v.actuators], servos, OutputPath.RC_OVERRIDE)
        assert r.problems == (), (path.name, r.problems)
        by_name = dict(zip([a.name for a in physical.actuators], actuator_channels(physical)))
        assert r.binding.channels == tuple(by_name[a.name] for a in v.actuators), path.name
        checked.append(path.stem)
    assert {"motorboat", "mu_asv", "mu_asv_identified", "touristant", "otter", "auv_2dof"} <= set(checked)
