"""Per-link telemetry scheduling in sim time: ArduPilot's stream groups and per-message intervals."""
from __future__ import annotations

from pymavlink.dialects.v20 import ardupilotmega as mavlink

# MAVLink message ids of what the SITL can stream (the ids from the dialect, not a table of our own)
MSG_IDS = {name: getattr(mavlink, f"MAVLINK_MSG_ID_{name}")
           for name in ("SYS_STATUS", "SYSTEM_TIME", "GPS_RAW_INT", "ATTITUDE", "ATTITUDE_QUATERNION",
                        "LOCAL_POSITION_NED", "GLOBAL_POSITION_INT", "SERVO_OUTPUT_RAW", "MISSION_CURRENT",
                        "RC_CHANNELS", "VFR_HUD", "BATTERY_STATUS", "EKF_STATUS_REPORT", "HOME_POSITION")}
MSG_NAMES = {v: k for k, v in MSG_IDS.items()}

# MAV_DATA_STREAM id -> messages
GROUPS = {
    2: ("SYS_STATUS", "GPS_RAW_INT", "MISSION_CURRENT"),  # EXTENDED_STATUS
    3: ("SERVO_OUTPUT_RAW", "RC_CHANNELS"),               # RC_CHANNELS
    6: ("GLOBAL_POSITION_INT", "LOCAL_POSITION_NED"),     # POSITION
    10: ("ATTITUDE",),                                    # EXTRA1
    11: ("VFR_HUD",),                                     # EXTRA2
    12: ("SYSTEM_TIME", "BATTERY_STATUS", "EKF_STATUS_REPORT"),  # EXTRA3
}
ROVER_DEFAULT_HZ = {2: 1.0, 3: 1.0, 6: 1.0, 10: 1.0, 11: 1.0, 12: 1.0}
SUB_DEFAULT_HZ = {2: 2.0, 3: 2.0, 6: 3.0, 10: 10.0, 11: 10.0, 12: 3.0}
HOME_POSITION_DEFAULT_S = 5.0


class StreamSchedule:
    def __init__(self, profile_name: str):
        self._default: dict[str, float | None] = {name: None for name in MSG_IDS}
        rates = SUB_DEFAULT_HZ if profile_name == "sub" else ROVER_DEFAULT_HZ
        for gid, hz in rates.items():
            for name in GROUPS[gid]:
                self._default[name] = 1.0 / hz
        self._default["HOME_POSITION"] = HOME_POSITION_DEFAULT_S
        self.interval_s: dict[str, float | None] = dict(self._default)
        self._next_s: dict[str, float] = {name: 0.0 for name in MSG_IDS}

    def request_data_stream(self, stream_id: int, rate_hz: int, start: bool) -> None:
        ids = list(GROUPS) if stream_id == 0 else [stream_id] if stream_id in GROUPS else []
        for gid in ids:
            for name in GROUPS[gid]:
                self.interval_s[name] = (1.0 / rate_hz) if (start and rate_hz > 0) else None

    def set_message_interval(self, msg_id: int, interval_us: float, now_s: float) -> bool:
        """MAV_CMD_SET_MESSAGE_INTERVAL: -1 disables, 0 restores the default. False if unknown id."""
        name = MSG_NAMES.get(msg_id)
        if name is None:
            return False
        if interval_us < 0:
            self.interval_s[name] = None
        elif interval_us == 0:
            self.interval_s[name] = self._default[name]
        else:
            self.interval_s[name] = interval_us / 1e6
        self._next_s[name] = now_s
        return True

    def interval_us(self, msg_id: int) -> int:
        name = MSG_NAMES.get(msg_id)
        if name is None:
            return 0
        iv = self.interval_s[name]
        return -1 if iv is None else int(round(iv * 1e6))

    def due(self, now_s: float) -> list[str]:
        out = []
        for name, iv in self.interval_s.items():
            if iv is not None and now_s + 1e-9 >= self._next_s[name]:
                out.append(name)
                # keep the cadence without bursts after a pause
                nxt = self._next_s[name] + iv
                self._next_s[name] = nxt if nxt > now_s else now_s + iv
        return out
