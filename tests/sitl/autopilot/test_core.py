"""ArduPilot's MAVLink rules, checked in process on sim time with real MAVLink frames."""
import math

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from tests.sitl.autopilot.harness import Gcs, make, ready_to_drive, run

ARM = mavlink.MAV_CMD_COMPONENT_ARM_DISARM


def _heartbeats(link):
    return link.take("HEARTBEAT")


def test_rover_heartbeat_fields_and_rate():
    ap, link, gcs = make("mu_asv")
    run(ap, 10.0)
    hbs = _heartbeats(link)
    assert len(hbs) in (10, 11)  # 1 Hz, the first at boot
    hb = hbs[-1]
    assert (hb.type, hb.autopilot, hb.custom_mode) == (11, 3, 0)          # boat, ArduPilot, MANUAL
    assert hb.base_mode == mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | mavlink.MAV_MODE_FLAG_MANUAL_INPUT_ENABLED
    assert hb.system_status == mavlink.MAV_STATE_STANDBY
    assert hb.get_srcSystem() == 1 and hb.get_srcComponent() == 1
    gcs.command(ARM, 1)
    gcs.command(mavlink.MAV_CMD_DO_SET_MODE, mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 4)  # HOLD
    run(ap, 1.0)
    hb = _heartbeats(link)[-1]
    assert hb.custom_mode == 4 and hb.system_status == mavlink.MAV_STATE_ACTIVE
    assert hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED
    assert not hb.base_mode & mavlink.MAV_MODE_FLAG_MANUAL_INPUT_ENABLED


def test_sub_heartbeat():
    ap, link, gcs = make("auv_2dof")
    run(ap, 1.0)
    hb = _heartbeats(link)[-1]
    assert (hb.type, hb.custom_mode) == (12, 19)  # submarine, ArduSub MANUAL


def test_time_boot_ms_follows_sim_time():
    ap, link, gcs = make()
    gcs.command(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, 30, 100_000)
    run(ap, 2.0)
    att = link.take("ATTITUDE")
    assert att[-1].time_boot_ms == pytest.approx(2000, abs=10)
    assert all(b.time_boot_ms > a.time_boot_ms for a, b in zip(att, att[1:]))


def _main_pwm(ap):
    return ap.outputs[0], ap.outputs[1], ap.outputs[2]


def test_overrides_only_from_sysid_mygcs():
    ap, link, gcs = ready_to_drive()
    stranger = Gcs(ap, link, sysid=200)
    stranger.override(ch3=1800)
    run(ap, 0.1)
    assert _main_pwm(ap)[:2] == (1500, 1500)
    gcs.override(ch3=1800)
    run(ap, 0.1)
    assert _main_pwm(ap)[0] > 1700 and _main_pwm(ap)[1] > 1700
    ap.params.set("SYSID_MYGCS", 200)
    stranger.override(ch3=1300)
    run(ap, 0.1)
    assert _main_pwm(ap)[0] < 1400


def test_rover_mixing_skid_steering_and_passthrough():
    ap, link, gcs = ready_to_drive()
    gcs.override(ch3=1700)
    run(ap, 0.05)
    # (1700 - 1500 - dz 30) / (1900 - 1500 - 30) of the servo's 400 us
    expect = round(1500 + 400 * 170 / 370)
    assert ap.outputs[:2] == [expect, expect]
    gcs.override(ch1=1900, ch3=1500)  # full right steering: left ahead, right astern
    run(ap, 0.05)
    assert ap.outputs[0] == 1900 and ap.outputs[1] == 1100
    gcs.override(ch4=1620)  # bow thruster on RCIN4 passthrough
    run(ap, 0.05)
    assert ap.outputs[2] == 1620


def test_touristant_rudder_and_throttle_functions():
    ap, link, gcs = ready_to_drive("touristant")
    gcs.override(ch1=1100, ch3=1900)
    run(ap, 0.05)
    assert ap.outputs[0] == 1900  # SERVO1 = Throttle (70)
    assert ap.outputs[1] == 1100  # SERVO2 = GroundSteering (26), full left


def test_release_values_per_channel_range():
    ap, link, gcs = ready_to_drive()
    gcs.override(ch3=1800, ch4=1700)
    run(ap, 0.05)
    gcs.override(ch3=65535)           # leave ch3 alone: still overridden
    run(ap, 0.05)
    assert ap.rc.value(3) == 1800
    gcs.override(ch3=0)               # release ch3 to the radio
    run(ap, 0.05)
    assert ap.rc.value(3) == 1500 and not ap.rc.overridden(3) and ap.rc.overridden(4)
    values = [65535] * 8 + [0] * 10
    values[9] = 1234                  # ch10 override
    gcs.send(gcs.mav.rc_channels_override_encode(1, 1, *values))
    assert ap.rc.value(10) == 1234
    values[9] = 0                     # 0 leaves ch10 alone
    gcs.send(gcs.mav.rc_channels_override_encode(1, 1, *values))
    assert ap.rc.value(10) == 1234
    values[9] = 65534                 # 65534 releases ch10
    gcs.send(gcs.mav.rc_channels_override_encode(1, 1, *values))
    assert not ap.rc.overridden(10)


def test_override_times_out_after_rc_override_time():
    ap, link, gcs = ready_to_drive()
    ap.params.set("RC_OVERRIDE_TIME", 1.0)
    gcs.override(ch3=1800)
    run(ap, 0.95)
    assert ap.outputs[0] > 1700
    run(ap, 0.1)
    assert ap.outputs[0] == 1500


@pytest.mark.parametrize("override_time,held", [(0.0, False), (-1.0, True)])
def test_override_time_zero_disables_and_minus_one_never_expires(override_time, held):
    ap, link, gcs = ready_to_drive()
    ap.params.set("RC_OVERRIDE_TIME", override_time)
    gcs.override(ch3=1800)
    run(ap, 10.0)
    assert (ap.outputs[0] > 1700) is held


def test_radio_failsafe_without_receiver_holds_and_says_so():
    ap, link, gcs = make()
    ap.params.set("SIM_RC_FAIL", 1)  # no receiver: overrides are the only RC input
    run(ap, 1.0, every=lambda: gcs.override(ch3=1500))
    assert gcs.command(ARM, 1).result == mavlink.MAV_RESULT_ACCEPTED
    keep = {"on": True}

    def pilot():
        if keep["on"] and round(ap.now_s * 100) % 10 == 0:  # 10 Hz
            gcs.override(ch3=1700)
    run(ap, 1.0, every=pilot)
    assert ap.mode == "MANUAL" and ap.outputs[0] > 1600
    keep["on"] = False
    link.take()
    t_stop = ap.now_s
    while ap.mode == "MANUAL" and ap.now_s - t_stop < 5.0:
        run(ap, 0.01)
    latency = ap.now_s - t_stop
    # 0.5 s without RC input, then FS_TIMEOUT 1.5 s, then FS_ACTION 2 = Hold
    assert 1.9 <= latency <= 2.2, latency
    assert ap.mode == "HOLD"
    texts = [m.text for m in link.take("STATUSTEXT")]
    assert "Radio Failsafe" in texts
    run(ap, 0.05)
    assert ap.outputs[:3] == [1500, 1500, 1500]
    link.take("HEARTBEAT")
    run(ap, 1.0)
    assert _heartbeats(link)[-1].system_status == mavlink.MAV_STATE_CRITICAL


def test_arming_refused_without_gps_unless_forced():
    ap, link, gcs = make()
    ap.params.set("SIM_GPS_DISABLE", 1)
    run(ap, 1.0)
    ack = gcs.command(ARM, 1)
    assert ack.result == mavlink.MAV_RESULT_FAILED and not ap.armed
    assert "PreArm: GPS 1: Bad fix" in [m.text for m in link.take("STATUSTEXT")]
    assert gcs.command(ARM, 1, 2989).result == mavlink.MAV_RESULT_ACCEPTED and ap.armed
    assert gcs.command(ARM, 0, 21196).result == mavlink.MAV_RESULT_ACCEPTED and not ap.armed


def test_disarmed_and_hold_outputs_are_neutral():
    ap, link, gcs = make()
    run(ap, 1.0)
    gcs.override(ch3=1900)
    run(ap, 0.05)
    assert ap.outputs[:3] == [1500, 1500, 1500]  # disarmed
    gcs.command(ARM, 1)
    gcs.override(ch3=1900)
    run(ap, 0.05)
    assert ap.outputs[0] == 1900
    gcs.command(mavlink.MAV_CMD_DO_SET_MODE, 1, 4)
    run(ap, 0.05)
    assert ap.outputs[:3] == [1500, 1500, 1500]


def test_mode_changes_need_the_custom_flag_and_a_known_mode():
    ap, link, gcs = make()
    assert gcs.command(mavlink.MAV_CMD_DO_SET_MODE, 0, 4).result == mavlink.MAV_RESULT_FAILED
    assert gcs.command(mavlink.MAV_CMD_DO_SET_MODE, 1, 2).result == mavlink.MAV_RESULT_FAILED  # 2 is no Rover mode
    gcs.send(gcs.mav.set_mode_encode(1, 1, 4))
    assert ap.mode == "HOLD"
    assert link.take("COMMAND_ACK")[-1].command == 11  # SET_MODE is acked with its message id


def test_every_command_is_acked_unknown_unsupported_others_ignored():
    ap, link, gcs = make()
    assert gcs.command(31000).result == mavlink.MAV_RESULT_UNSUPPORTED
    assert gcs.command(ARM, 1, target=42) is None  # for another system: no answer, no effect
    assert not ap.armed


def test_request_message_autopilot_version_and_home():
    ap, link, gcs = make()
    assert gcs.command(mavlink.MAV_CMD_REQUEST_MESSAGE, 148).result == mavlink.MAV_RESULT_ACCEPTED
    av = link.take("AUTOPILOT_VERSION")[-1]
    for bit in (8192, 4, 8, 131072):
        assert av.capabilities & bit
    gcs.command(mavlink.MAV_CMD_REQUEST_MESSAGE, 242)
    home = link.take("HOME_POSITION")[-1]
    assert home.latitude == 350000000 and home.longitude == 1398000000
    assert gcs.command(mavlink.MAV_CMD_REQUEST_MESSAGE, 9999).result == mavlink.MAV_RESULT_FAILED


def test_timesync_answers_with_own_time():
    ap, link, gcs = make()
    run(ap, 1.5)
    gcs.send(gcs.mav.timesync_encode(0, 123456789))
    ts = link.take("TIMESYNC")[-1]
    assert ts.ts1 == 123456789 and ts.tc1 == pytest.approx(1.5e9, rel=1e-3)


def test_message_interval_and_data_stream_rates():
    ap, link, gcs = make()
    gcs.command(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, 30, 20_000)   # ATTITUDE at 50 Hz
    gcs.command(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, 74, -1)       # no VFR_HUD
    gcs.send(gcs.mav.request_data_stream_encode(1, 1, 6, 5, 1))     # POSITION at 5 Hz
    link.take()
    run(ap, 2.0)
    assert len(link.take("ATTITUDE")) == pytest.approx(100, abs=1)
    assert len(link.take("VFR_HUD")) == 0
    assert len(link.take("LOCAL_POSITION_NED")) == pytest.approx(10, abs=1)
    assert len(link.take("SYS_STATUS")) == pytest.approx(2, abs=1)  # Rover default 1 Hz
    gcs.command(mavlink.MAV_CMD_GET_MESSAGE_INTERVAL, 30)
    assert link.take("MESSAGE_INTERVAL")[-1].interval_us == 20_000


def test_streams_are_per_link():
    from tests.sitl.autopilot.harness import CaptureLink
    ap, link, gcs = make()
    other = CaptureLink()
    ap.add_link(other)
    gcs.command(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, 30, 20_000)
    run(ap, 1.0)
    assert len(link.take("ATTITUDE")) >= 49 and len(other.take("ATTITUDE")) <= 2


def test_gps_sensor_rate_and_noise():
    ap, link, gcs = make()
    gcs.command(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, 24, 200_000)
    run(ap, 20.0)
    fixes = link.take("GPS_RAW_INT")
    assert len(fixes) == pytest.approx(100, abs=2)
    assert all(f.fix_type == 3 and f.satellites_visible == 12 for f in fixes)
    lat_m = [(f.lat - 350000000) * 1e-7 * math.pi / 180 * 6378137 for f in fixes]
    sd = (sum(x * x for x in lat_m) / len(lat_m)) ** 0.5
    assert 0.2 < sd < 0.45  # SIM_GPS_NOISE 0.3 m


def test_params_list_read_set_c_cast():
    ap, link, gcs = make()
    gcs.send(gcs.mav.param_request_list_encode(1, 1))
    run(ap, 0.5)
    values = link.take("PARAM_VALUE")
    assert len(values) == len(ap.params)
    assert sorted(v.param_index for v in values) == list(range(len(ap.params)))
    assert all(v.param_count == len(ap.params) for v in values)
    gcs.send(gcs.mav.param_request_read_encode(1, 1, b"SYSID_MYGCS", -1))
    v = link.take("PARAM_VALUE")[-1]
    assert (v.param_id, v.param_value, v.param_type) == ("SYSID_MYGCS", 255.0, mavlink.MAV_PARAM_TYPE_INT16)
    idx = ap.params.index_of("RC_OVERRIDE_TIME")
    gcs.send(gcs.mav.param_request_read_encode(1, 1, b"", idx))
    assert link.take("PARAM_VALUE")[-1].param_id == "RC_OVERRIDE_TIME"
    gcs.send(gcs.mav.param_set_encode(1, 1, b"SYSID_MYGCS", 254.7, mavlink.MAV_PARAM_TYPE_INT16))
    assert link.take("PARAM_VALUE")[-1].param_value == 254.0  # C cast truncates
    gcs.send(gcs.mav.param_set_encode(1, 1, b"FS_TIMEOUT", 0.2, mavlink.MAV_PARAM_TYPE_REAL32))
    echo = link.take("PARAM_VALUE")[-1]
    assert echo.param_id == "FS_TIMEOUT" and echo.param_value == pytest.approx(1.5)  # refused: old value


def test_mission_upload_download_clear_set_current():
    ap, link, gcs = make()
    gcs.send(gcs.mav.mission_count_encode(1, 1, 3, 0))
    for seq in range(3):
        req = link.take("MISSION_REQUEST_INT")[-1]
        assert req.seq == seq
        gcs.send(gcs.mav.mission_item_int_encode(1, 1, seq, 6, 16, 0, 1, 0, 0, 0, 0,
                                                 350000000 + seq * 1000, 1398000000, 0.0, 0))
    assert link.take("MISSION_ACK")[-1].type == mavlink.MAV_MISSION_ACCEPTED
    gcs.send(gcs.mav.mission_request_list_encode(1, 1, 0))
    assert link.take("MISSION_COUNT")[-1].count == 3
    gcs.send(gcs.mav.mission_request_int_encode(1, 1, 0, 0))
    home = link.take("MISSION_ITEM_INT")[-1]
    assert home.seq == 0 and home.x == 350000000  # seq 0 stays the autopilot's home
    gcs.send(gcs.mav.mission_request_int_encode(1, 1, 2, 0))
    assert link.take("MISSION_ITEM_INT")[-1].x == 350002000
    gcs.send(gcs.mav.mission_set_current_encode(1, 1, 2))
    assert link.take("MISSION_CURRENT")[-1].seq == 2
    gcs.send(gcs.mav.mission_clear_all_encode(1, 1, 0))
    gcs.send(gcs.mav.mission_request_list_encode(1, 1, 0))
    assert link.take("MISSION_COUNT")[-1].count == 1


def test_do_set_servo_only_on_unassigned_outputs():
    ap, link, gcs = ready_to_drive()
    assert gcs.command(mavlink.MAV_CMD_DO_SET_SERVO, 3, 1700).result == mavlink.MAV_RESULT_FAILED
    ap.params.set("SERVO3_FUNCTION", 0)
    assert gcs.command(mavlink.MAV_CMD_DO_SET_SERVO, 3, 1700).result == mavlink.MAV_RESULT_ACCEPTED
    gcs.command(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, 36, 100_000)
    run(ap, 0.2)
    assert link.take("SERVO_OUTPUT_RAW")[-1].servo3_raw == 1700
    assert ap.vessel.actuator_outputs[2] > 0.0  # the bow thruster pushes


def test_manual_control_maps_to_sticks_and_is_gated():
    ap, link, gcs = ready_to_drive()
    Gcs(ap, link, sysid=77).send(gcs.mav.manual_control_encode(1, 0, 0, 800, 0, 0))
    run(ap, 0.05)
    assert ap.rc.value(3) == 1500
    gcs.send(gcs.mav.manual_control_encode(1, 0, 0, 800, 0, 0))
    assert ap.rc.value(3) == 1900


def test_sub_channels_drive_forward_and_roll():
    ap, link, gcs = ready_to_drive("auv_2dof")
    gcs.override(ch5=1800, ch2=1300)
    run(ap, 2.0, every=lambda: gcs.override(ch5=1800, ch2=1300))
    assert ap.outputs[0] > 1700 and ap.outputs[1] < 1400
    assert ap.vessel.state[4] > 0.3 and ap.vessel.state[3] < -0.05  # surging, rolled to port


def test_mavftp_open_gets_a_nak():
    ap, link, gcs = make()
    import struct
    payload = struct.pack("<HBBBBBBI", 7, 0, 4, 16, 0, 0, 0, 0) + b"@PARAM/param.pck"
    gcs.send(gcs.mav.file_transfer_protocol_encode(0, 1, 1, list(payload.ljust(251, b"\0"))))
    reply = bytes(link.take("FILE_TRANSFER_PROTOCOL")[-1].payload)
    seq, session, opcode, size, req_opcode = struct.unpack_from("<HBBBB", reply)
    assert (seq, opcode, req_opcode, reply[12]) == (8, 129, 4, 10)


def test_garbage_is_skipped_and_the_link_keeps_serving():
    import random
    ap, link, gcs = make()
    rnd = random.Random(1)
    good = gcs.mav.param_request_read_encode(1, 1, b"SYSID_MYGCS", -1).pack(gcs.mav)
    for i in range(3000):
        kind = i % 4
        if kind == 0:
            data = bytes(rnd.getrandbits(8) for _ in range(rnd.randint(1, 300)))
        elif kind == 1:
            data = good[:rnd.randint(1, len(good) - 1)]           # truncated
        elif kind == 2:
            b = bytearray(good)
            b[rnd.randrange(len(b))] ^= 1 << rnd.randrange(8)     # bit flip / wrong CRC
            data = bytes(b)
        else:
            data = bytes([0xFD, rnd.randint(0, 255), 0, 0, 0, 1, 1]) + bytes(rnd.getrandbits(8) for _ in range(40))
        for m in link.decode(data):
            ap.handle(link, m)
    link.take()
    # a half-received frame at the end can swallow what follows (as on a real UART) until its
    # claimed length (at most 280 bytes) is used up; retries then get through
    answers = []
    for _ in range(10):
        gcs.send(gcs.mav.param_request_read_encode(1, 1, b"SYSID_MYGCS", -1))
        answers += link.take("PARAM_VALUE")
        if answers:
            break
    assert answers and answers[-1].param_value == 255.0
    assert link.bad_frames > 100
    run(ap, 1.0)
    assert link.take("HEARTBEAT")
