"""Clocks for the control loop.

``WallClock``: the onboard computer's monotonic clock (on the boat).  ``VehicleClock``: the
autopilot's own time (time_boot_ms), extrapolated between messages at a known speed-up, so
the loop runs at its rate in *vehicle* seconds against a SITL running N times faster.
"""
from __future__ import annotations

import time


class WallClock:
    speedup = 1.0

    def now(self) -> float:
        return time.monotonic()

    def sleep_until(self, t: float) -> None:
        delay = t - self.now()
        if delay > 0:
            time.sleep(delay)

    def observe(self, time_boot_ms: int) -> None:
        pass


class VehicleClock:
    def __init__(self, speedup: float = 1.0):
        self.speedup = speedup
        self._base_vehicle_s: float | None = None
        self._base_wall_s = 0.0

    def observe(self, time_boot_ms: int) -> None:
        """Re-anchor on the autopilot's time; a jump back means it rebooted (start over)."""
        t = time_boot_ms / 1000.0
        wall = time.monotonic()
        if self._base_vehicle_s is None:
            self._base_vehicle_s, self._base_wall_s = t, wall
            return
        predicted = self.now()
        if t < predicted - 5.0:  # reboot
            self._base_vehicle_s, self._base_wall_s = t, wall
        elif t > predicted:  # only move forward, so the loop's time never runs backwards
            self._base_vehicle_s, self._base_wall_s = t, wall

    def now(self) -> float:
        if self._base_vehicle_s is None:
            return 0.0
        return self._base_vehicle_s + (time.monotonic() - self._base_wall_s) * self.speedup

    def sleep_until(self, t: float) -> None:
        delay = (t - self.now()) / self.speedup
        if delay > 0:
            time.sleep(delay)
