"""The simulated autopilot's telemetry: a table from message id to its encoder.

Each encoder takes the autopilot and the link's MAVLink encoder and returns the message, or
None when there is nothing to send (no GPS fix for a position).  ``build`` looks one up (streams,
MAV_CMD_REQUEST_MESSAGE); a message id that is not in the table is not served.
"""
from __future__ import annotations

import math

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from companion.frames import EAST, HEADING, NORTH, ROLL, ROLL_RATE, SURGE, SWAY, YAW_RATE, body_to_ned
from sitl.autopilot.failsafes import RADIO_LOSS_S
from sitl.autopilot.mixer import normalize_rc
from sitl.autopilot.sensors import ned_to_lat_lon

CAPABILITIES = (mavlink.MAV_PROTOCOL_CAPABILITY_MAVLINK2 | mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_INT
                | mavlink.MAV_PROTOCOL_CAPABILITY_COMMAND_INT | mavlink.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST
                | mavlink.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_LOCAL_NED
                | mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_FENCE | mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_RALLY)
SENSORS = (mavlink.MAV_SYS_STATUS_SENSOR_3D_GYRO | mavlink.MAV_SYS_STATUS_SENSOR_3D_ACCEL
           | mavlink.MAV_SYS_STATUS_SENSOR_3D_MAG | mavlink.MAV_SYS_STATUS_SENSOR_GPS
           | mavlink.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS | mavlink.MAV_SYS_STATUS_SENSOR_RC_RECEIVER
           | mavlink.MAV_SYS_STATUS_AHRS | mavlink.MAV_SYS_STATUS_SENSOR_BATTERY
           | mavlink.MAV_SYS_STATUS_PREARM_CHECK)


def _fixed(ap) -> bool:
    return ap.sensors.gps is not None and ap.sensors.gps.fix_type >= 3


def _ned_velocity(ap) -> tuple[float, float]:
    x = ap.vessel.state
    return body_to_ned(x[SURGE], x[SWAY], x[HEADING])


def heartbeat(ap, mav):
    if ap.failsafe:
        status = mavlink.MAV_STATE_CRITICAL
    else:
        status = mavlink.MAV_STATE_ACTIVE if ap.armed else mavlink.MAV_STATE_STANDBY
    return mav.heartbeat_encode(ap.profile.mav_type, mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA,
                                ap.profile.base_mode(ap.mode, ap.armed), ap.profile.modes[ap.mode], status)


def autopilot_version(ap, mav):
    return mav.autopilot_version_encode(CAPABILITIES, 0x04060000 | 0xFF, 0, 0, 0, b"\0" * 8, b"\0" * 8,
                                        b"\0" * 8, 0x1209, 0x5741, 0x5349544C, b"\0" * 18)


def home_position(ap, mav):
    h = ap.home
    q = [math.cos(math.radians(h.heading_deg) / 2), 0.0, 0.0, math.sin(math.radians(h.heading_deg) / 2)]
    return mav.home_position_encode(int(h.lat_deg * 1e7), int(h.lon_deg * 1e7), int(h.alt_m * 1000),
                                    0.0, 0.0, 0.0, q, 0.0, 0.0, 0.0, 0)


def attitude(ap, mav):
    x, p = ap.vessel.state, ap.params
    roll, pitch, yaw, rr, pr, yr = ap.sensors.attitude(
        x[ROLL], 0.0, x[HEADING], x[ROLL_RATE], x[YAW_RATE], p["SIM_ATT_NOISE"], p["SIM_GYR_NOISE"], p["SIM_GYR_BIAS_Z"])
    return mav.attitude_encode(ap.time_boot_ms, roll, pitch, yaw, rr, pr, yr)


def attitude_quaternion(ap, mav):
    x = ap.vessel.state
    cr, sr, cy, sy = math.cos(x[ROLL] / 2), math.sin(x[ROLL] / 2), math.cos(x[HEADING] / 2), math.sin(x[HEADING] / 2)
    return mav.attitude_quaternion_encode(ap.time_boot_ms, cr * cy, sr * cy, -sr * sy, cr * sy, x[ROLL_RATE], 0.0,
                                          x[YAW_RATE])


def global_position_int(ap, mav):
    if not _fixed(ap):
        return None
    x = ap.vessel.state
    vn, ve = _ned_velocity(ap)
    lat, lon = ned_to_lat_lon(x[NORTH], x[EAST], ap.home)
    hdg = int(round(math.degrees(x[HEADING]) % 360.0 * 100)) % 36000
    return mav.global_position_int_encode(ap.time_boot_ms, int(round(lat * 1e7)), int(round(lon * 1e7)),
                                          int(ap.home.alt_m * 1000), 0, int(vn * 100), int(ve * 100), 0, hdg)


def local_position_ned(ap, mav):
    if not _fixed(ap):
        return None
    x = ap.vessel.state
    vn, ve = _ned_velocity(ap)
    return mav.local_position_ned_encode(ap.time_boot_ms, x[NORTH], x[EAST], 0.0, vn, ve, 0.0)


def gps_raw_int(ap, mav):
    gps = ap.sensors.gps
    if gps is None:
        return None
    return mav.gps_raw_int_encode(int(ap.now_s * 1e6), gps.fix_type, int(round(gps.lat_deg * 1e7)),
                                  int(round(gps.lon_deg * 1e7)), int(gps.alt_m * 1000), gps.eph_cm, 65535,
                                  int(round(gps.ground_speed_m_s * 100)), int(round(gps.course_deg * 100)) % 36000,
                                  gps.satellites)


def vfr_hud(ap, mav):
    x, p = ap.vessel.state, ap.params
    vn, ve = _ned_velocity(ap)
    ground = math.hypot(vn, ve)
    thr_ch = int(p["RCMAP_THROTTLE"]) if ap.profile.name == "rover" else 5  # Sub: forward stick
    active = ap.armed and ap.mode in ap.profile.manual_modes
    throttle = int(round(100 * abs(normalize_rc(ap.rc.value(thr_ch), thr_ch, p)))) if active else 0
    return mav.vfr_hud_encode(ground, ground, int(round(math.degrees(x[HEADING]))) % 360, min(100, throttle), 0.0, 0.0)


def sys_status(ap, mav):
    # no fence configured: ArduPilot still reports the fence bit healthy (not breached)
    health = SENSORS | mavlink.MAV_SYS_STATUS_GEOFENCE
    if not _fixed(ap):
        health &= ~mavlink.MAV_SYS_STATUS_SENSOR_GPS
    if ap.rc.last_input_s is None or ap.now_s - ap.rc.last_input_s > RADIO_LOSS_S:
        health &= ~mavlink.MAV_SYS_STATUS_SENSOR_RC_RECEIVER
    if ap.prearm_failures():
        health &= ~mavlink.MAV_SYS_STATUS_PREARM_CHECK
    return mav.sys_status_encode(SENSORS, SENSORS, health, 150, min(65535, int(ap.battery_voltage() * 1000)),
                                 min(32767, int(ap.current_a * 100)), ap._remaining_pct(), 0, 0, 0, 0, 0, 0)


def battery_status(ap, mav):
    cells = [min(65534, int(ap.battery_voltage() * 1000))] + [65535] * 9
    return mav.battery_status_encode(0, mavlink.MAV_BATTERY_FUNCTION_ALL, mavlink.MAV_BATTERY_TYPE_LION,
                                     32767, cells, min(32767, int(ap.current_a * 100)),
                                     min(2**31 - 1, int(ap.consumed_mah)), -1, ap._remaining_pct())


def system_time(ap, mav):
    return mav.system_time_encode(0, ap.time_boot_ms)  # no real-time clock in the simulation


def rc_channels(ap, mav):
    vals = [v if v is not None else 0 for v in ap.rc.values()]
    present = ap.rc.receiver_present or ap.rc.any_override()
    return mav.rc_channels_encode(ap.time_boot_ms, 18 if present else 0, *vals[:18], 255 if present else 0)


def servo_output_raw(ap, mav):
    return mav.servo_output_raw_encode(int(ap.now_s * 1e6) & 0xFFFFFFFF, 0, *ap.outputs[:16])


def ekf_status_report(ap, mav):
    variance = 0.05 if ap.ekf_uses_gps else 0.0
    return mav.ekf_status_report_encode(ap.ekf_flags(), variance, variance, 0.02, 0.03, 0.0)


def mission_current(ap, mav):
    # as ArduPilot (GCS_Common send_mission_current): total without home, the state machine's state;
    # this SITL stores missions but never runs one, so "not started" (mission_mode 0)
    total = ap.mission.count - 1
    state = mavlink.MISSION_STATE_NO_MISSION if total <= 0 else mavlink.MISSION_STATE_NOT_STARTED
    return mav.mission_current_encode(ap.mission.current_seq, total, state, 0)


ENCODERS = {
    mavlink.MAVLINK_MSG_ID_HEARTBEAT: heartbeat,
    mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION: autopilot_version,
    mavlink.MAVLINK_MSG_ID_HOME_POSITION: home_position,
    mavlink.MAVLINK_MSG_ID_ATTITUDE: attitude,
    mavlink.MAVLINK_MSG_ID_ATTITUDE_QUATERNION: attitude_quaternion,
    mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: global_position_int,
    mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED: local_position_ned,
    mavlink.MAVLINK_MSG_ID_GPS_RAW_INT: gps_raw_int,
    mavlink.MAVLINK_MSG_ID_VFR_HUD: vfr_hud,
    mavlink.MAVLINK_MSG_ID_SYS_STATUS: sys_status,
    mavlink.MAVLINK_MSG_ID_BATTERY_STATUS: battery_status,
    mavlink.MAVLINK_MSG_ID_SYSTEM_TIME: system_time,
    mavlink.MAVLINK_MSG_ID_RC_CHANNELS: rc_channels,
    mavlink.MAVLINK_MSG_ID_SERVO_OUTPUT_RAW: servo_output_raw,
    mavlink.MAVLINK_MSG_ID_EKF_STATUS_REPORT: ekf_status_report,
    mavlink.MAVLINK_MSG_ID_MISSION_CURRENT: mission_current,
}


def build(ap, mav, msg_id: int):
    enc = ENCODERS.get(msg_id)
    return enc(ap, mav) if enc is not None else None
