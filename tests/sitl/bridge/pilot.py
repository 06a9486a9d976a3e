"""A ground station for the bridged firmware's tests: pymavlink on SERIAL0 as sysid 255 (the
firmware's MAV_GCS_SYSID), streams, arming, RC overrides, and every timed message kept with
the firmware's clock."""
from __future__ import annotations

import math
import time

import numpy as np
from pymavlink import mavutil

LAT0_DEG, LON0_DEG = -35.363261, 149.165230      # smc_tools.bridged_firmware.HOME_NORTH
LOCATION_SCALING_M = 0.011131884502145034        # ArduPilot's metres per 1e-7 degree of latitude
OVERRIDE_TIME_S = 6.0
STREAMS_HZ = {33: 20, 30: 25, 74: 10, 36: 20, 2: 5}   # GLOBAL_POSITION_INT, ATTITUDE, VFR_HUD, SERVO_OUTPUT_RAW, SYSTEM_TIME


class Pilot:
    def __init__(self, url: str, timeout_s: float = 30.0):
        self.c = mavutil.mavlink_connection(url, source_system=255, source_component=190, retries=20)
        if self.c.wait_heartbeat(timeout=timeout_s) is None:
            raise AssertionError(f"no HEARTBEAT from the firmware at {url}")
        self.fw_s = 0.0
        self.msgs: list[tuple[float, object]] = []    # (firmware s, message)
        self.texts: list[str] = []
        self.modes: list[tuple[float, int, bool]] = []   # (firmware s, custom_mode, armed) per HEARTBEAT
        self.streams()

    def streams(self) -> None:
        for msg_id, hz in STREAMS_HZ.items():
            self.c.mav.command_long_send(1, 1, 511, 0, msg_id, int(1e6 / hz), 0, 0, 0, 0, 0)

    def _take(self, m) -> None:
        ty = m.get_type()
        if hasattr(m, "time_boot_ms"):
            self.fw_s = max(self.fw_s, m.time_boot_ms / 1e3)
        elif hasattr(m, "time_usec") and ty == "SERVO_OUTPUT_RAW":
            self.fw_s = max(self.fw_s, m.time_usec / 1e6)
        if ty == "STATUSTEXT":
            self.texts.append(m.text)
        elif ty == "HEARTBEAT" and m.get_srcSystem() == 1 and m.get_srcComponent() == 1:
            self.modes.append((self.fw_s, m.custom_mode, bool(m.base_mode & mavutil.mavlink.MAV_MODE_FLAG_SAFETY_ARMED)))
        if ty in ("GLOBAL_POSITION_INT", "ATTITUDE", "VFR_HUD", "SERVO_OUTPUT_RAW", "LOCAL_POSITION_NED"):
            self.msgs.append((self.fw_s, m))

    def pump(self, wall_s: float) -> None:
        end = time.monotonic() + wall_s
        while time.monotonic() < end:
            m = self.c.recv_match(blocking=True, timeout=max(0.0, min(0.05, end - time.monotonic())))
            if m is not None:
                self._take(m)

    @property
    def armed(self) -> bool:
        return bool(self.modes) and self.modes[-1][2]

    def arm(self, timeout_wall_s: float = 60.0) -> float:
        """Arms (MANUAL) once the pre-arm checks pass (the EKF using GPS); the firmware time it did.
        First RC_OVERRIDE_TIME 6 s (default 3 s): at 5x that is 1.2 s of wall time for the overrides
        ``drive`` sends every 0.05 s, so a stall of the test process up to ~1.1 s does not let them
        lapse (at 10x 0.55 s; with 3 s and 0.1 s at 5x it was 0.5 s)."""
        self.c.mav.param_set_send(1, 1, b"RC_OVERRIDE_TIME", OVERRIDE_TIME_S, mavutil.mavlink.MAV_PARAM_TYPE_REAL32)
        echo = self.c.recv_match(type="PARAM_VALUE", blocking=True, timeout=5,
                                 condition="PARAM_VALUE.param_id == 'RC_OVERRIDE_TIME'")
        if echo is None or echo.param_value != OVERRIDE_TIME_S:
            raise AssertionError(f"RC_OVERRIDE_TIME not set to {OVERRIDE_TIME_S:g} s: {echo}")
        end = time.monotonic() + timeout_wall_s
        while time.monotonic() < end:
            self.c.mav.command_long_send(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0)
            self.pump(0.5)
            if self.armed:
                return self.fw_s
        raise AssertionError(f"the firmware did not arm: {self.texts[-10:]}")

    def drive(self, fw_seconds: float, rc=lambda t: {}, wall_timeout_s: float = 120.0) -> None:
        """RC overrides from ``rc(firmware s since start) -> {channel: us}`` at 20 Hz of wall time
        (4 Hz of firmware time at 5x; ``arm``'s RC_OVERRIDE_TIME 6 s holds them between), for
        ``fw_seconds`` of firmware time."""
        start = self.fw_s
        end_wall = time.monotonic() + wall_timeout_s
        while self.fw_s - start < fw_seconds:
            if time.monotonic() > end_wall:
                raise AssertionError(f"firmware time stalled at {self.fw_s:.1f} s")
            ch = rc(self.fw_s - start)
            values = [ch.get(n, 0) for n in range(1, 9)]   # 0: release that channel
            self.c.mav.rc_channels_override_send(1, 1, *values)
            self.pump(0.05)

    def series(self, mtype: str, since_s: float = 0.0):
        return [(t, m) for t, m in self.msgs if m.get_type() == mtype and t >= since_s]

    def close(self) -> None:
        self.c.close()


def gpi_ned(m) -> tuple[float, float]:
    """GLOBAL_POSITION_INT as north, east metres about the home."""
    return ((m.lat - LAT0_DEG * 1e7) * LOCATION_SCALING_M,
            (m.lon - LON0_DEG * 1e7) * LOCATION_SCALING_M * math.cos(math.radians(LAT0_DEG)))


def wrap_deg(a):
    return (np.asarray(a) + 180.0) % 360.0 - 180.0
