"""The simulated autopilot: ArduPilot's MAVLink behaviour around the dynamics library.

Driven by the runtime with sim time: ``handle(link, msg)`` for every decoded message and
``step()`` once per physics step; it answers and streams through each link's own MAVLink
encoder (``link.mav``) and ``link.send(msg)``.  No sockets and no clock reads here.

This module holds the state, arming, the step and the dispatch of incoming messages; the rest
is found by name beside it: ``failsafes.py``, ``battery.py``, ``services.py`` (parameters,
commands, missions, MAVFTP), ``telemetry.py`` (message id -> encoder), ``session.py`` (per link).
"""
from __future__ import annotations

import logging
import math
import struct

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from companion.config.vehicle import Vehicle
from companion.frames import EAST, HEADING, NORTH, SURGE, SWAY, body_to_ned
from companion.thruster_data import PWM_NEUTRAL_US
from sitl.autopilot import telemetry
from sitl.autopilot.battery import Battery
from sitl.autopilot.failsafes import RADIO_LOSS_S, Failsafes
from sitl.autopilot.mission import MissionStore
from sitl.autopilot.mixer import mix
from sitl.autopilot.params import MAX_SERVO_CHANNELS, actuator_channels, default_params
from sitl.autopilot.profiles import FIRMWARES, profile_for_frame
from sitl.autopilot.rc_input import RcInput
from sitl.autopilot.sensors import Home, Sensors
from sitl.autopilot.services import (ACCEPTED, DENIED, FAILED, FORCE_ARM, FORCE_DISARM,  # noqa: F401 (re-exported)
                                     PARAMS_PER_STEP, TEMP_REJECTED, UNSUPPORTED, CommandService, FtpService,
                                     MissionService, ParamService, param_name)
from sitl.autopilot.session import LinkSession
from sitl.autopilot.streams import MSG_IDS, StreamSchedule
from sitl.autopilot.telemetry import CAPABILITIES, SENSORS  # noqa: F401 (re-exported)
from sitl.environment import EnvironmentConfig
from sitl.vessel import Vessel

log = logging.getLogger("sitl")

UPLOAD_TIMEOUT_S = 5.0


class Autopilot(Failsafes, ParamService, CommandService, MissionService, FtpService):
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
        self.sessions: dict = {}           # link -> LinkSession
        self.last_gcs_s: float | None = None
        self.last_pilot_s: float | None = None
        self.radio_lost_since: float | None = None
        self.failsafe: set[str] = set()
        self._next_gps_s = 0.0
        self._next_heartbeat_s = 0.0
        self._step_count = 0
        self.outputs = self._mix()
        from sitl.actuators import thrust_table
        self.battery = Battery(tuple(max(abs(t) for t in thrust_table(a, vehicle.battery.voltage_v)[1])
                                     if a.kind == "thruster" else 0.0 for a in vehicle.actuators))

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

    @property
    def current_a(self) -> float:
        return self.battery.current_a

    @property
    def consumed_mah(self) -> float:
        return self.battery.consumed_mah

    def add_link(self, link) -> None:
        self.sessions[link] = LinkSession(StreamSchedule(self.profile.name))
        link.mav.srcSystem, link.mav.srcComponent = self.sysid, 1
        self.links.append(link)

    def remove_link(self, link) -> None:
        if link in self.links:
            self.links.remove(link)
        self.sessions.pop(link, None)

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
        pwm = [float(self.outputs[n - 1]) if self.outputs[n - 1] else PWM_NEUTRAL_US for n in self.channels]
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

    def battery_voltage(self) -> float:
        return self.battery.voltage(self.params["SIM_BATT_VOLTAGE"])

    def _battery(self) -> None:
        self.battery.step(self.vessel.actuator_outputs, self.params["SIM_BATT_VOLTAGE"], self.vessel.dt_s)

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

    # ----- outgoing -----------------------------------------------------------------------
    def _telemetry(self) -> None:
        now = self.now_s
        beat = now + 1e-9 >= self._next_heartbeat_s
        if beat:
            self._next_heartbeat_s += 1.0
        for link in self.links:
            session = self.sessions[link]
            if session.upload is not None and now - session.upload.last_activity_s > UPLOAD_TIMEOUT_S:
                session.upload = None
            if beat:
                link.send(telemetry.heartbeat(self, link.mav))
            for name in session.streams.due(now):
                try:
                    m = telemetry.build(self, link.mav, MSG_IDS[name])
                    if m is not None:
                        link.send(m)
                except (struct.error, ValueError, OverflowError) as exc:  # never let telemetry stop the autopilot
                    log.error("cannot send %s: %s", name, exc)

    def _build(self, link, msg_id: int):
        return telemetry.build(self, link.mav, msg_id)

    def _remaining_pct(self) -> int:
        return self.battery.remaining_pct(self.params["BATT_CAPACITY"])


_param_name = param_name
