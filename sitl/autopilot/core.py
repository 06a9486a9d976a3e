"""The simulated autopilot: ArduPilot's MAVLink behaviour around the dynamics library.

Driven by the runtime with sim time: ``handle(link, msg)`` for every decoded message and
``step()`` once per physics step; it answers and streams through each link's own MAVLink
encoder (``link.mav``) and ``link.send(msg)``.  No sockets and no clock reads here.
"""
from __future__ import annotations

import logging
import math
import struct

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from companion.config.vehicle import Vehicle
from companion.frames import EAST, HEADING, NORTH, ROLL, ROLL_RATE, SURGE, SWAY, YAW_RATE, body_to_ned
from sitl.autopilot.mission import MissionItem, MissionStore, UploadSession
from sitl.autopilot.mixer import mix, normalize_rc
from sitl.autopilot.params import MAX_SERVO_CHANNELS, actuator_channels, default_params
from sitl.autopilot.profiles import FIRMWARES, profile_for_frame
from sitl.autopilot.rc_input import RcInput
from sitl.autopilot.sensors import Home, Sensors, ned_to_lat_lon
from sitl.autopilot.streams import MSG_IDS, StreamSchedule
from sitl.environment import EnvironmentConfig
from sitl.vessel import Vessel

log = logging.getLogger("sitl")

ACCEPTED, TEMP_REJECTED, DENIED, UNSUPPORTED, FAILED = 0, 1, 2, 3, 4
FORCE_ARM, FORCE_DISARM = 2989, 21196
RADIO_LOSS_S = 0.5
PARAMS_PER_STEP = 20
UPLOAD_TIMEOUT_S = 5.0
FTP_OPEN_RO, FTP_NAK, FTP_ERR_FILE_NOT_FOUND, FTP_ERR_UNKNOWN = 4, 129, 10, 7
CAPABILITIES = (mavlink.MAV_PROTOCOL_CAPABILITY_MAVLINK2 | mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_INT
                | mavlink.MAV_PROTOCOL_CAPABILITY_COMMAND_INT | mavlink.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST
                | mavlink.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_LOCAL_NED
                | mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_FENCE | mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_RALLY)
SENSORS = (mavlink.MAV_SYS_STATUS_SENSOR_3D_GYRO | mavlink.MAV_SYS_STATUS_SENSOR_3D_ACCEL
           | mavlink.MAV_SYS_STATUS_SENSOR_3D_MAG | mavlink.MAV_SYS_STATUS_SENSOR_GPS
           | mavlink.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS | mavlink.MAV_SYS_STATUS_SENSOR_RC_RECEIVER
           | mavlink.MAV_SYS_STATUS_AHRS | mavlink.MAV_SYS_STATUS_SENSOR_BATTERY
           | mavlink.MAV_SYS_STATUS_PREARM_CHECK)


class Autopilot:
    def __init__(self, vehicle: Vehicle, environment: EnvironmentConfig | None = None, seed: int = 0,
                 home: Home = Home(35.0, 139.8, 0.0, 0.0), dt_s: float = 0.01, firmware: str = "bundled"):
        self.vehicle = vehicle
        self.profile = profile_for_frame(vehicle.frame)
        self.firmware = FIRMWARES[firmware]
        self.params = default_params(vehicle, self.profile, self.firmware)
        self.first_fix_s: float | None = None
        self.ekf_uses_gps = False
        self.channels = actuator_channels(vehicle)  # SERVOn of each actuator
        self.home = home
        self.vessel = Vessel(vehicle, environment, dt_s=dt_s, seed=seed)
        self.vessel.reset(state=[0.0, 0.0, math.radians(home.heading_deg), 0.0, 0.0, 0.0, 0.0, 0.0])
        self.sensors = Sensors(seed)
        self.rc = RcInput()
        self.mode = self.profile.initial_mode
        self.armed = False
        self.armed_at_s = 0.0
        self.servo_set: dict[int, int] = {}
        self.outputs = [0] * MAX_SERVO_CHANNELS
        self.mission = MissionStore(home.lat_deg, home.lon_deg, home.alt_m)
        self.links: list = []
        self.last_gcs_s: float | None = None
        self.last_pilot_s: float | None = None
        self.radio_lost_since: float | None = None
        self.failsafe: set[str] = set()
        self.consumed_mah = 0.0
        self.current_a = 0.0
        self._next_gps_s = 0.0
        self._next_heartbeat_s = 0.0
        self._step_count = 0
        self.outputs = self._mix()
        from sitl.actuators import thrust_table
        self._max_thrust = [max(abs(t) for t in thrust_table(a, vehicle.battery.voltage_v)[1]) if a.kind == "thruster"
                            else 0.0 for a in vehicle.actuators]

    # ----- time and state -------------------------------------------------------------------
    @property
    def now_s(self) -> float:
        return self.vessel.time_s

    @property
    def time_boot_ms(self) -> int:
        return int(self.now_s * 1000.0) & 0xFFFFFFFF

    @property
    def sysid(self) -> int:
        return int(self.params["SYSID_THISMAV"])

    @property
    def gcs_sysid(self) -> float:
        return self.params[self.firmware.gcs_sysid_param]

    def add_link(self, link) -> None:
        link.streams = StreamSchedule(self.profile.name)
        link.param_queue = []
        link.upload = None
        link.mav.srcSystem, link.mav.srcComponent = self.sysid, 1
        self.links.append(link)

    def remove_link(self, link) -> None:
        if link in self.links:
            self.links.remove(link)

    def statustext(self, text: str, severity: int = mavlink.MAV_SEVERITY_INFO) -> None:
        log.info("STATUSTEXT %s", text)
        for link in self.links:
            link.send(link.mav.statustext_encode(severity, text.encode()[:50]))

    def set_mode(self, name: str) -> None:
        if name != self.mode:
            log.info("mode %s -> %s", self.mode, name)
        self.mode = name

    # ----- arming -------------------------------------------------------------------------
    def prearm_failures(self) -> list[str]:
        if not self.params["ARMING_CHECK"]:
            return []
        fails = []
        gps = self.sensors.gps
        if gps is None or gps.fix_type < 3:
            fails.append("PreArm: GPS 1: Bad fix")
        elif not self.ekf_uses_gps:  # real Rover until "EKF3 IMU0 is using GPS" (measured on master)
            fails.append("PreArm: AHRS: not using configured AHRS type")
        if self.rc.last_input_s is None or self.now_s - self.rc.last_input_s > RADIO_LOSS_S:
            fails.append("PreArm: RC not found")
        volt = self.battery_voltage()
        if self.params["BATT_ARM_VOLT"] > 0 and volt < self.params["BATT_ARM_VOLT"]:
            fails.append("PreArm: Battery 1 below minimum arming voltage")
        return fails

    def arm(self, force: bool) -> int:
        if self.armed:
            return ACCEPTED
        fails = [] if force else self.prearm_failures()
        if fails:
            for f in fails:
                self.statustext(f, mavlink.MAV_SEVERITY_CRITICAL)
            return FAILED
        self.armed = True
        self.armed_at_s = self.now_s
        self.statustext("Throttle armed")
        return ACCEPTED

    def disarm(self, reason: str = "") -> int:
        if self.armed:
            self.armed = False
            self.statustext("Throttle disarmed" + (f" ({reason})" if reason else ""))
        return ACCEPTED

    # ----- the per-step loop -------------------------------------------------------------------
    def step(self) -> None:
        now = self.now_s
        p = self.params
        self.rc.receiver_present = p["SIM_RC_FAIL"] == 0
        for ch in range(5, 9):
            self.rc.receiver[ch - 1] = int(p[f"SIM_RC{ch}"])
        if self.rc.receiver_present:
            self.rc.receiver_frame(now)
        self.rc.expire(now, p["RC_OVERRIDE_TIME"])
        self._failsafes(now)
        self.outputs = self._mix()
        pwm = [float(self.outputs[n - 1]) if self.outputs[n - 1] else 1500.0 for n in self.channels]
        self.vessel.step(pwm)
        self._battery()
        if self.now_s + 1e-9 >= self._next_gps_s:
            self._sample_gps()
            self._next_gps_s += 1.0 / p["SIM_GPS_HZ"]
            self._ekf()
        self._step_count += 1
        self._pace_params()
        self._telemetry()

    def _mix(self) -> list[int]:
        manual = self.mode in self.profile.manual_modes
        return mix(self.profile.name, manual, self.armed, self.rc.values(), self.params, self.servo_set)

    def _failsafes(self, now: float) -> None:
        p = self.params
        if self.profile.name == "rover" and p["FS_THR_ENABLE"]:
            thr = self.rc.value(int(p["RCMAP_THROTTLE"]))
            lost = (self.rc.last_input_s is None or now - self.rc.last_input_s > RADIO_LOSS_S
                    or (thr is not None and thr < p["FS_THR_VALUE"]))
            if lost and self.radio_lost_since is None:
                self.radio_lost_since = now
            elif not lost and self.radio_lost_since is not None:
                self.radio_lost_since = None
                if "radio" in self.failsafe:
                    self.failsafe.discard("radio")
                    self.statustext("Radio Failsafe Cleared")
            if (lost and self.armed and "radio" not in self.failsafe
                    and now - self.radio_lost_since >= p["FS_TIMEOUT"]):
                self.failsafe.add("radio")
                self._failsafe_action("Radio")
        gcs_enable = p["FS_GCS_ENABLE"]
        if gcs_enable and self.armed:
            stale = self.last_gcs_s is None or now - self.last_gcs_s > p["FS_GCS_TIMEOUT"]
            if stale and "gcs" not in self.failsafe:
                self.failsafe.add("gcs")
                if self.profile.name == "sub":
                    self.statustext("GCS Failsafe", mavlink.MAV_SEVERITY_WARNING)
                    if gcs_enable == 2:
                        self.disarm("GCS failsafe")
                else:
                    self._failsafe_action("GCS")
        if "gcs" in self.failsafe and self.last_gcs_s is not None and now - self.last_gcs_s <= p["FS_GCS_TIMEOUT"]:
            self.failsafe.discard("gcs")
            self.statustext("GCS Failsafe Cleared")
        if self.profile.name == "sub" and self.armed and p["FS_PILOT_INPUT"]:
            since = max(self.last_pilot_s or 0.0, self.armed_at_s)
            if now - since > p["FS_PILOT_TIMEOUT"] and "pilot" not in self.failsafe:
                self.failsafe.add("pilot")
                self.statustext("Lost manual control", mavlink.MAV_SEVERITY_CRITICAL)
                if p["FS_PILOT_INPUT"] == 2:
                    self.disarm("pilot input failsafe")
        if "pilot" in self.failsafe and (not self.armed or (self.last_pilot_s and now - self.last_pilot_s < 0.1)):
            self.failsafe.discard("pilot")

    def _failsafe_action(self, kind: str) -> None:
        action = int(self.params["FS_ACTION"])
        self.statustext(f"{kind} Failsafe", mavlink.MAV_SEVERITY_WARNING)
        if action == 0:
            return
        if action == 5 or action == 6:
            self.disarm(f"{kind} failsafe")
            return
        # 1 RTL, 2 Hold, 3 SmartRTL or RTL, 4 SmartRTL or Hold: this SITL holds in all of them
        self.set_mode("HOLD" if action in (2, 4) else "RTL")

    def battery_voltage(self) -> float:
        # simple sag: 0.02 V per amp drawn
        return max(0.0, self.params["SIM_BATT_VOLTAGE"] - 0.02 * self.current_a)

    def _battery(self) -> None:
        # electrical power ~ (thrust / max)^1.5, 300 W per thruster at full thrust (a T200 at 16 V)
        volts = max(1.0, self.params["SIM_BATT_VOLTAGE"])
        power = sum(300.0 * (abs(x) / m) ** 1.5 for x, m in zip(self.vessel.actuator_outputs, self._max_thrust) if m > 0)
        self.current_a = 0.5 + power / volts
        self.consumed_mah += self.current_a * self.vessel.dt_s / 3.6

    def _sample_gps(self) -> None:
        x = self.vessel.state
        vn, ve = body_to_ned(x[SURGE], x[SWAY], x[HEADING])
        p = self.params
        self.sensors.sample_gps(x[NORTH], x[EAST], vn, ve, self.home, bool(p["SIM_GPS_DISABLE"]),
                                int(p["SIM_GPS_NUMSATS"]), p["SIM_GPS_NOISE"], p["SIM_GPS_VNOISE"])

    def _ekf(self) -> None:
        """The EKF holds a constant position until ekf_gps_delay_s after the first 3D fix, then
        fuses GPS while there is a fix (announced as ArduPilot's EKF3 does)."""
        fix = self.sensors.gps is not None and self.sensors.gps.fix_type >= 3
        if fix and self.first_fix_s is None:
            self.first_fix_s = self.now_s
        uses = fix and self.first_fix_s is not None and self.now_s >= self.first_fix_s + self.firmware.ekf_gps_delay_s
        if uses and not self.ekf_uses_gps:
            self.statustext("EKF3 IMU0 is using GPS")
        elif self.ekf_uses_gps and not uses:
            self.statustext("EKF3 IMU0 has stopped aiding", mavlink.MAV_SEVERITY_WARNING)
        self.ekf_uses_gps = uses

    def ekf_flags(self) -> int:
        # the real Rover's values: 0xa7 (attitude, velocities, constant position) before GPS, 0x33f after
        return 0x33F if self.ekf_uses_gps else 0xA7

    # ----- incoming messages -----------------------------------------------------------------
    def _for_us(self, msg, field: str = "target_system") -> bool:
        target = getattr(msg, field, 0)
        return target in (0, self.sysid)

    def handle(self, link, msg) -> None:
        mtype = msg.get_type()
        if mtype == "BAD_DATA":
            return
        src = msg.get_srcSystem()
        if src == self.gcs_sysid and mtype == "HEARTBEAT":
            self.last_gcs_s = self.now_s
        handler = getattr(self, f"_on_{mtype.lower()}", None)
        if handler is not None:
            try:
                handler(link, msg)
            except (ValueError, TypeError, OverflowError, struct.error) as exc:  # absurd values
                log.warning("refused %s from %d: %s", mtype, src, exc)

    def _on_rc_channels_override(self, link, msg) -> None:
        if msg.get_srcSystem() != self.gcs_sysid or not self._for_us(msg):
            return
        values = [getattr(msg, f"chan{i}_raw", 0) for i in range(1, 19)]
        if self.rc.apply_override(values, self.now_s, self.params["RC_OVERRIDE_TIME"]):
            self.last_gcs_s = self.now_s
            self.last_pilot_s = self.now_s

    def _on_manual_control(self, link, msg) -> None:
        if msg.get_srcSystem() != self.gcs_sysid or not self._for_us(msg, "target"):
            return
        def pwm(v):  # -1000..1000 -> 1000..2000 us, as ArduPilot's manual_override
            return int(max(1000, min(2000, 1500 + int(v) // 2)))
        values = [65535] * 8 + [0] * 10
        if self.profile.name == "rover":
            values[int(self.params["RCMAP_ROLL"]) - 1] = pwm(msg.y)
            values[int(self.params["RCMAP_THROTTLE"]) - 1] = pwm(msg.z)
        else:
            values[4], values[5], values[3] = pwm(msg.x), pwm(msg.y), pwm(msg.r)
            values[2] = int(max(1000, min(2000, 1000 + int(msg.z))))
        self.rc.apply_override(values, self.now_s, self.params["RC_OVERRIDE_TIME"])
        self.last_gcs_s = self.now_s
        self.last_pilot_s = self.now_s

    def _on_set_mode(self, link, msg) -> None:
        if not self._for_us(msg):
            return
        result = self._mode_request(msg.base_mode, msg.custom_mode)
        link.send(link.mav.command_ack_encode(mavlink.MAVLINK_MSG_ID_SET_MODE, result))

    def _mode_request(self, base_mode: float, custom_mode: float) -> int:
        if not (int(base_mode) & mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED):
            return FAILED
        name = self.profile.mode_name(int(custom_mode))
        if name is None:
            return FAILED
        self.set_mode(name)
        return ACCEPTED

    def _on_request_data_stream(self, link, msg) -> None:
        if self._for_us(msg):
            link.streams.request_data_stream(msg.req_stream_id, msg.req_message_rate, bool(msg.start_stop))

    def _on_timesync(self, link, msg) -> None:
        if msg.tc1 == 0:
            link.send(link.mav.timesync_encode(int(self.now_s * 1e9), msg.ts1))

    # parameters
    def _param_value(self, link, name: str):
        p = self.params.get(name)
        return link.mav.param_value_encode(name.encode(), p.value, p.ptype, len(self.params), self.params.index_of(name))

    def _on_param_request_list(self, link, msg) -> None:
        if self._for_us(msg):
            link.param_queue = list(range(len(self.params)))

    def _pace_params(self) -> None:
        for link in self.links:
            for _ in range(min(PARAMS_PER_STEP, len(link.param_queue))):
                link.send(self._param_value(link, self.params.by_index(link.param_queue.pop(0)).name))

    def _on_param_request_read(self, link, msg) -> None:
        if not self._for_us(msg):
            return
        if msg.param_index >= 0:
            p = self.params.by_index(msg.param_index)
        else:
            p = self.params.get(_param_name(msg.param_id))
        if p is not None:
            link.send(self._param_value(link, p.name))

    def _on_param_set(self, link, msg) -> None:
        if not self._for_us(msg):
            return
        name = _param_name(msg.param_id)
        if name not in self.params:
            log.warning("PARAM_SET of unknown %s", name)
            return
        if not self.params.set(name, float(msg.param_value)):
            log.warning("PARAM_SET %s=%r refused", name, msg.param_value)
        if name == "SYSID_THISMAV":
            for lk in self.links:
                lk.mav.srcSystem = self.sysid
        for lk in self.links:  # ArduPilot announces a change on every link
            lk.send(self._param_value(lk, name))

    # commands
    def _on_command_long(self, link, msg) -> None:
        self._command(link, msg, [msg.param1, msg.param2, msg.param3, msg.param4, msg.param5, msg.param6, msg.param7])

    def _on_command_int(self, link, msg) -> None:
        self._command(link, msg, [msg.param1, msg.param2, msg.param3, msg.param4, msg.x, msg.y, msg.z])

    def _command(self, link, msg, prm) -> None:
        if not self._for_us(msg) or getattr(msg, "target_component", 0) not in (0, 1):
            return
        cmd = msg.command
        after = []
        if cmd == mavlink.MAV_CMD_COMPONENT_ARM_DISARM:
            if prm[0] == 1:
                result = self.arm(force=int(prm[1]) == FORCE_ARM)
            elif prm[0] == 0:
                result = self.disarm()
            else:
                result = DENIED
        elif cmd == mavlink.MAV_CMD_DO_SET_MODE:
            result = self._mode_request(prm[0], prm[1])
        elif cmd == mavlink.MAV_CMD_SET_MESSAGE_INTERVAL:
            result = self._message_interval(link, int(prm[0]), prm[1])
        elif cmd == mavlink.MAV_CMD_GET_MESSAGE_INTERVAL:
            result = ACCEPTED
            after.append(link.mav.message_interval_encode(int(prm[0]), link.streams.interval_us(int(prm[0]))))
        elif cmd == mavlink.MAV_CMD_REQUEST_MESSAGE:
            m = self._build(link, int(prm[0]))
            result = ACCEPTED if m is not None else FAILED
            if m is not None:
                after.append(m)
        elif cmd == mavlink.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES:
            result = ACCEPTED
            after.append(self._autopilot_version(link))
        elif cmd == mavlink.MAV_CMD_GET_HOME_POSITION:
            result = ACCEPTED
            after.append(self._home_position(link))
        elif cmd == mavlink.MAV_CMD_DO_SET_SERVO:
            n, value = int(prm[0]), int(prm[1])
            if 1 <= n <= MAX_SERVO_CHANNELS and self.params[f"SERVO{n}_FUNCTION"] == 0 and 0 <= value <= 2200:
                self.servo_set[n] = value
                result = ACCEPTED
            else:
                result = FAILED
        elif cmd == mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH:
            result = self._mode_request(mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, self.profile.modes.get("RTL", -1))
        else:
            result = UNSUPPORTED
        link.send(link.mav.command_ack_encode(cmd, result, 0, 0, msg.get_srcSystem(), msg.get_srcComponent()))
        for m in after:
            link.send(m)

    def _message_interval(self, link, msg_id: int, interval_us: float) -> int:
        """ArduPilot's cap: an interval (whole ms) under 1.25 main-loop periods is DENIED, said
        in a STATUSTEXT, and the stream keeps its old rate."""
        loop_period_us = 1e6 / max(1.0, self.params["SCHED_LOOP_RATE"])
        if interval_us > 0 and int(interval_us / 1000.0) * 800 < loop_period_us:
            self.statustext(f"Requested rate for message ID {msg_id} too fast. Increase SCHED_LOOP_RATE")
            return DENIED
        return ACCEPTED if link.streams.set_message_interval(msg_id, interval_us, self.now_s) else FAILED

    # missions
    def _on_mission_request_list(self, link, msg) -> None:
        if not self._for_us(msg):
            return
        mtype = getattr(msg, "mission_type", 0)
        count = self.mission.count if mtype == 0 else 0
        link.send(link.mav.mission_count_encode(msg.get_srcSystem(), msg.get_srcComponent(), count, mtype))

    def _send_item(self, link, msg, seq: int) -> None:
        mtype = getattr(msg, "mission_type", 0)
        if mtype != 0 or not (0 <= seq < self.mission.count):
            link.send(link.mav.mission_ack_encode(msg.get_srcSystem(), msg.get_srcComponent(),
                                                  mavlink.MAV_MISSION_INVALID_SEQUENCE, mtype))
            return
        it = self.mission.items[seq]
        link.send(link.mav.mission_item_int_encode(
            msg.get_srcSystem(), msg.get_srcComponent(), it.seq, it.frame, it.command,
            int(seq == self.mission.current_seq), it.autocontinue, it.param1, it.param2, it.param3, it.param4,
            it.x, it.y, it.z, 0))

    def _on_mission_request_int(self, link, msg) -> None:
        if self._for_us(msg):
            self._send_item(link, msg, msg.seq)

    def _on_mission_request(self, link, msg) -> None:
        if self._for_us(msg):
            self._send_item(link, msg, msg.seq)

    def _on_mission_count(self, link, msg) -> None:
        if not self._for_us(msg):
            return
        mtype = getattr(msg, "mission_type", 0)
        if mtype != 0:
            link.send(link.mav.mission_ack_encode(msg.get_srcSystem(), msg.get_srcComponent(),
                                                  mavlink.MAV_MISSION_UNSUPPORTED, mtype))
            return
        if msg.count == 0:
            self.mission.clear()
            link.send(link.mav.mission_ack_encode(msg.get_srcSystem(), msg.get_srcComponent(),
                                                  mavlink.MAV_MISSION_ACCEPTED, 0))
            return
        link.upload = UploadSession(msg.count, msg.get_srcSystem(), msg.get_srcComponent(), [], self.now_s)
        link.send(link.mav.mission_request_int_encode(msg.get_srcSystem(), msg.get_srcComponent(), 0, 0))

    def _on_mission_item_int(self, link, msg) -> None:
        self._receive_item(link, msg, msg.x, msg.y)

    def _on_mission_item(self, link, msg) -> None:
        self._receive_item(link, msg, int(round(msg.x * 1e7)), int(round(msg.y * 1e7)))

    def _receive_item(self, link, msg, x: int, y: int) -> None:
        up = link.upload
        if up is None or not self._for_us(msg):
            return
        if msg.seq != up.next_seq:  # repeated or out of order: ask again for what we need
            link.send(link.mav.mission_request_int_encode(up.peer_sysid, up.peer_compid, up.next_seq, 0))
            return
        up.received.append(MissionItem(msg.seq, msg.frame, msg.command, msg.current, msg.autocontinue,
                                       msg.param1, msg.param2, msg.param3, msg.param4, x, y, msg.z))
        up.last_activity_s = self.now_s
        if up.next_seq < up.count:
            link.send(link.mav.mission_request_int_encode(up.peer_sysid, up.peer_compid, up.next_seq, 0))
            return
        self.mission.replace_all(up.received)
        link.upload = None
        link.send(link.mav.mission_ack_encode(up.peer_sysid, up.peer_compid, mavlink.MAV_MISSION_ACCEPTED, 0))

    def _on_mission_clear_all(self, link, msg) -> None:
        if self._for_us(msg):
            self.mission.clear()
            link.send(link.mav.mission_ack_encode(msg.get_srcSystem(), msg.get_srcComponent(),
                                                  mavlink.MAV_MISSION_ACCEPTED, getattr(msg, "mission_type", 0)))

    def _on_mission_set_current(self, link, msg) -> None:
        if self._for_us(msg) and self.mission.set_current(msg.seq):
            link.send(link.mav.mission_current_encode(self.mission.current_seq))

    def _on_file_transfer_protocol(self, link, msg) -> None:
        """MAVFTP: this SITL has no file system; every request gets a NAK, so MAVProxy and QGC
        fall back to the parameter protocol at once (open of @PARAM/param.pck included)."""
        if msg.target_system not in (0, self.sysid):
            return
        payload = bytes(msg.payload)
        seq, session, opcode = struct.unpack_from("<HBB", payload, 0)
        error = FTP_ERR_FILE_NOT_FOUND if opcode == FTP_OPEN_RO else FTP_ERR_UNKNOWN
        reply = struct.pack("<HBBBBBBI", (seq + 1) & 0xFFFF, session, FTP_NAK, 1, opcode, 0, 0, 0) + bytes([error])
        link.send(link.mav.file_transfer_protocol_encode(0, msg.get_srcSystem(), msg.get_srcComponent(),
                                                         list(reply.ljust(251, b"\0"))))

    # ----- outgoing -----------------------------------------------------------------------
    def _telemetry(self) -> None:
        now = self.now_s
        beat = now + 1e-9 >= self._next_heartbeat_s
        if beat:
            self._next_heartbeat_s += 1.0
        for link in self.links:
            if link.upload is not None and now - link.upload.last_activity_s > UPLOAD_TIMEOUT_S:
                link.upload = None
            if beat:
                link.send(self._heartbeat(link))
            for name in link.streams.due(now):
                try:
                    m = self._build(link, MSG_IDS[name])
                    if m is not None:
                        link.send(m)
                except (struct.error, ValueError, OverflowError) as exc:  # never let telemetry stop the autopilot
                    log.error("cannot send %s: %s", name, exc)

    def _heartbeat(self, link):
        if self.failsafe:
            status = mavlink.MAV_STATE_CRITICAL
        else:
            status = mavlink.MAV_STATE_ACTIVE if self.armed else mavlink.MAV_STATE_STANDBY
        return link.mav.heartbeat_encode(self.profile.mav_type, mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA,
                                         self.profile.base_mode(self.mode, self.armed),
                                         self.profile.modes[self.mode], status)

    def _autopilot_version(self, link):
        return link.mav.autopilot_version_encode(CAPABILITIES, 0x04060000 | 0xFF, 0, 0, 0, b"\0" * 8, b"\0" * 8,
                                                 b"\0" * 8, 0x1209, 0x5741, 0x5349544C, b"\0" * 18)

    def _home_position(self, link):
        h = self.home
        q = [math.cos(math.radians(h.heading_deg) / 2), 0.0, 0.0, math.sin(math.radians(h.heading_deg) / 2)]
        return link.mav.home_position_encode(int(h.lat_deg * 1e7), int(h.lon_deg * 1e7), int(h.alt_m * 1000),
                                             0.0, 0.0, 0.0, q, 0.0, 0.0, 0.0, 0)

    def _build(self, link, msg_id: int):
        mav, x, p = link.mav, self.vessel.state, self.params
        t_ms = self.time_boot_ms
        gps = self.sensors.gps
        if msg_id == mavlink.MAVLINK_MSG_ID_HEARTBEAT:
            return self._heartbeat(link)
        if msg_id == mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION:
            return self._autopilot_version(link)
        if msg_id == mavlink.MAVLINK_MSG_ID_HOME_POSITION:
            return self._home_position(link)
        if msg_id == mavlink.MAVLINK_MSG_ID_ATTITUDE:
            roll, pitch, yaw, rr, pr, yr = self.sensors.attitude(
                x[ROLL], 0.0, x[HEADING], x[ROLL_RATE], x[YAW_RATE], p["SIM_ATT_NOISE"], p["SIM_GYR_NOISE"], p["SIM_GYR_BIAS_Z"])
            return mav.attitude_encode(t_ms, roll, pitch, yaw, rr, pr, yr)
        if msg_id == mavlink.MAVLINK_MSG_ID_ATTITUDE_QUATERNION:
            cr, sr, cy, sy = math.cos(x[ROLL] / 2), math.sin(x[ROLL] / 2), math.cos(x[HEADING] / 2), math.sin(x[HEADING] / 2)
            return mav.attitude_quaternion_encode(t_ms, cr * cy, sr * cy, -sr * sy, cr * sy, x[ROLL_RATE], 0.0, x[YAW_RATE])
        vn, ve = body_to_ned(x[SURGE], x[SWAY], x[HEADING])
        if msg_id == mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT:
            if gps is None or gps.fix_type < 3:
                return None
            lat, lon = ned_to_lat_lon(x[NORTH], x[EAST], self.home)
            hdg = int(round(math.degrees(x[HEADING]) % 360.0 * 100)) % 36000
            return mav.global_position_int_encode(t_ms, int(round(lat * 1e7)), int(round(lon * 1e7)),
                                                  int(self.home.alt_m * 1000), 0, int(vn * 100), int(ve * 100), 0, hdg)
        if msg_id == mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED:
            if gps is None or gps.fix_type < 3:
                return None
            return mav.local_position_ned_encode(t_ms, x[NORTH], x[EAST], 0.0, vn, ve, 0.0)
        if msg_id == mavlink.MAVLINK_MSG_ID_GPS_RAW_INT:
            if gps is None:
                return None
            return mav.gps_raw_int_encode(int(self.now_s * 1e6), gps.fix_type, int(round(gps.lat_deg * 1e7)),
                                          int(round(gps.lon_deg * 1e7)), int(gps.alt_m * 1000), gps.eph_cm, 65535,
                                          int(round(gps.ground_speed_m_s * 100)), int(round(gps.course_deg * 100)) % 36000,
                                          gps.satellites)
        if msg_id == mavlink.MAVLINK_MSG_ID_VFR_HUD:
            ground = math.hypot(vn, ve)
            thr_ch = int(p["RCMAP_THROTTLE"]) if self.profile.name == "rover" else 5  # Sub: forward stick
            active = self.armed and self.mode in self.profile.manual_modes
            throttle = int(round(100 * abs(normalize_rc(self.rc.value(thr_ch), thr_ch, p)))) if active else 0
            return mav.vfr_hud_encode(ground, ground, int(round(math.degrees(x[HEADING]))) % 360, min(100, throttle), 0.0, 0.0)
        if msg_id == mavlink.MAVLINK_MSG_ID_SYS_STATUS:
            # no fence configured: ArduPilot still reports the fence bit healthy (not breached)
            health = SENSORS | mavlink.MAV_SYS_STATUS_GEOFENCE
            if gps is None or gps.fix_type < 3:
                health &= ~mavlink.MAV_SYS_STATUS_SENSOR_GPS
            if self.rc.last_input_s is None or self.now_s - self.rc.last_input_s > RADIO_LOSS_S:
                health &= ~mavlink.MAV_SYS_STATUS_SENSOR_RC_RECEIVER
            if self.prearm_failures():
                health &= ~mavlink.MAV_SYS_STATUS_PREARM_CHECK
            return mav.sys_status_encode(SENSORS, SENSORS, health, 150, min(65535, int(self.battery_voltage() * 1000)),
                                         min(32767, int(self.current_a * 100)), self._remaining_pct(), 0, 0, 0, 0, 0, 0)
        if msg_id == mavlink.MAVLINK_MSG_ID_BATTERY_STATUS:
            cells = [min(65534, int(self.battery_voltage() * 1000))] + [65535] * 9
            return mav.battery_status_encode(0, mavlink.MAV_BATTERY_FUNCTION_ALL, mavlink.MAV_BATTERY_TYPE_LION,
                                             32767, cells, min(32767, int(self.current_a * 100)),
                                             min(2**31 - 1, int(self.consumed_mah)), -1,
                                             self._remaining_pct())
        if msg_id == mavlink.MAVLINK_MSG_ID_SYSTEM_TIME:
            return mav.system_time_encode(0, t_ms)  # no real-time clock in the simulation
        if msg_id == mavlink.MAVLINK_MSG_ID_RC_CHANNELS:
            vals = [v if v is not None else 0 for v in self.rc.values()]
            present = self.rc.receiver_present or self.rc.any_override()
            return mav.rc_channels_encode(t_ms, 18 if present else 0, *vals[:18], 255 if present else 0)
        if msg_id == mavlink.MAVLINK_MSG_ID_SERVO_OUTPUT_RAW:
            o = self.outputs
            return mav.servo_output_raw_encode(int(self.now_s * 1e6) & 0xFFFFFFFF, 0, *o[:16])
        if msg_id == mavlink.MAVLINK_MSG_ID_EKF_STATUS_REPORT:
            variance = 0.05 if self.ekf_uses_gps else 0.0
            return mav.ekf_status_report_encode(self.ekf_flags(), variance, variance, 0.02, 0.03, 0.0)
        if msg_id == mavlink.MAVLINK_MSG_ID_MISSION_CURRENT:
            return mav.mission_current_encode(self.mission.current_seq)
        return None

    def _remaining_pct(self) -> int:
        cap = self.params["BATT_CAPACITY"]
        return int(max(0.0, min(100.0, 100.0 * (1.0 - self.consumed_mah / cap)))) if cap > 0 else -1


def _param_name(param_id) -> str:
    if isinstance(param_id, bytes):
        param_id = param_id.decode(errors="replace")
    return param_id.split("\0", 1)[0]
