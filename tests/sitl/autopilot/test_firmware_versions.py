"""The bundled SITL's ArduPilot version profiles: GCS sysid name, rate refusal, late EKF GPS use,
and outputs wired by the vehicle file's servo_channel (the motorboat: rudder SERVO1, throttle SERVO3)."""
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from companion.config.vehicle import load_vehicle
from sitl.autopilot.core import Autopilot
from tests.sitl.autopilot.harness import CaptureLink, Gcs, run


def _make(vehicle="motorboat", firmware="4.7"):
    ap = Autopilot(load_vehicle(vehicle), firmware=firmware)
    link = CaptureLink()
    ap.add_link(link)
    return ap, link, Gcs(ap, link)


def _read(gcs, link, name):
    link.take("PARAM_VALUE")
    gcs.send(gcs.mav.param_request_read_encode(1, 1, name.encode(), -1))
    return link.take("PARAM_VALUE")


def test_gcs_sysid_param_name_follows_the_version():
    for version, present, absent in (("4.7", "MAV_GCS_SYSID", "SYSID_MYGCS"), ("4.6", "SYSID_MYGCS", "MAV_GCS_SYSID"),
                                     ("bundled", "SYSID_MYGCS", "MAV_GCS_SYSID")):
        ap, link, gcs = _make(firmware=version)
        (v,) = _read(gcs, link, present)
        assert (v.param_id, v.param_value) == (present, 255.0)
        assert _read(gcs, link, absent) == []   # ArduPilot: no reply at all for a name it lacks


def test_overrides_accepted_from_mav_gcs_sysid_on_47():
    ap, link, gcs = _make(firmware="4.7")
    ap.params.set("MAV_GCS_SYSID", 200)
    run(ap, 1.0)
    gcs.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1, 2989)
    gcs.override(ch3=1700)
    run(ap, 0.05)
    assert ap.outputs[2] == 1500  # from 255: dropped
    other = Gcs(ap, link, sysid=200)
    other.override(ch3=1700)
    run(ap, 0.05)
    assert ap.outputs[2] > 1600


def test_message_interval_denied_above_08_of_the_loop_rate():
    ap, link, gcs = _make(firmware="4.7")
    run(ap, 0.1)
    link.take()
    ack = gcs.command(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, 30, 20_000)  # 50 Hz on a 50 Hz loop
    assert ack.result == mavlink.MAV_RESULT_DENIED
    (text,) = link.take("STATUSTEXT")
    assert text.text.startswith("Requested rate for message ID 30 too fast. Increas")
    for interval_us in (25_000, 40_000):  # 40 and 25 Hz are served
        assert gcs.command(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, 30, interval_us).result == mavlink.MAV_RESULT_ACCEPTED
    link.take()
    run(ap, 2.0)
    stamps = [m.time_boot_ms for m in link.take("ATTITUDE")]
    assert 24.0 <= (len(stamps) - 1) / ((stamps[-1] - stamps[0]) / 1000.0) <= 26.0
    ap.params.set("SCHED_LOOP_RATE", 400)
    assert gcs.command(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, 30, 5_000).result == mavlink.MAV_RESULT_ACCEPTED
    bundled, blink, bgcs = _make(firmware="bundled")
    assert bgcs.command(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, 30, 5_000).result == mavlink.MAV_RESULT_ACCEPTED


def test_ekf_uses_gps_late_and_says_so():
    ap, link, gcs = _make(firmware="4.7")
    gcs.command(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, 193, 500_000)
    run(ap, 30.0)
    flags = {m.flags for m in link.take("EKF_STATUS_REPORT")}
    assert flags == {0xA7}
    assert not ap.ekf_uses_gps
    link.take("STATUSTEXT")
    assert gcs.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == mavlink.MAV_RESULT_FAILED
    assert "PreArm: AHRS: not using configured AHRS type" in [m.text for m in link.take("STATUSTEXT")]
    run(ap, 10.0)
    assert ap.ekf_uses_gps
    assert link.take("EKF_STATUS_REPORT")[-1].flags == 0x33F
    assert "EKF3 IMU0 is using GPS" in [m.text for m in link.take("STATUSTEXT")]
    assert gcs.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == mavlink.MAV_RESULT_ACCEPTED
    ap2, link2, gcs2 = _make(firmware="bundled")
    run(ap2, 0.5)
    assert ap2.ekf_uses_gps  # the bundled profile fuses the first fix at once


def test_motorboat_rudder_on_servo1_throttle_on_servo3():
    ap, link, gcs = _make(firmware="4.7")
    assert [ap.params[f"SERVO{n}_FUNCTION"] for n in (1, 2, 3)] == [26.0, 0.0, 70.0]
    run(ap, 1.0)
    gcs.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1, 2989)
    gcs.override(ch1=1700, ch3=1600)

    def keep():
        gcs.override(ch1=1700, ch3=1600)
    run(ap, 10.0, every=keep)
    assert ap.outputs[0] > 1600 and ap.outputs[1] == 0 and ap.outputs[2] > 1550
    assert ap.vessel.state[4] > 2.0   # surge from SERVO3's throttle, not SERVO2's nothing
    assert abs(ap.vessel.state[6]) > 0.1  # and the rudder on SERVO1 turns it
