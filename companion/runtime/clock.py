"""The one clock of the companion: every other module asks a ``Clock`` for time, none imports ``time``.

A clock has two faces:

- *loop time* (``now``, ``sleep_until``, ``observe``): the seconds the control loop runs on.
  ``WallClock``: the onboard computer's monotonic clock (on the boat).  ``VehicleClock``: the
  autopilot's own time (time_boot_ms), extrapolated between messages at a known speed-up, so
  the loop runs at its rate in *vehicle* seconds against a SITL running N times faster.
- *wall time* (``wall``, ``sleep``, ``unix``): start-up timeouts, the tick's own cost, log
  timestamps.  ``SimClock`` (tests) makes both faces one simulated time that only moves when
  told to, so a test on it asserts exact latencies.
"""
from __future__ import annotations

import time
from typing import Protocol, runtime_checkable


@runtime_checkable
class Clock(Protocol):
    speedup: float

    def now(self) -> float: ...                      # loop seconds
    def sleep_until(self, t: float) -> None: ...     # until loop time t
    def observe(self, time_boot_ms: int) -> None: ...  # the autopilot's time_boot_ms, as it comes
    def wall(self) -> float: ...                     # monotonic wall seconds (timeouts, tick cost)
    def sleep(self, wall_s: float) -> None: ...      # wall seconds
    def unix(self) -> float: ...                     # seconds since the epoch (log rows, file names)


class _Wall:
    """The wall face shared by the real clocks."""

    def wall(self) -> float:
        return time.monotonic()

    def sleep(self, wall_s: float) -> None:
        if wall_s > 0:
            time.sleep(wall_s)

    def unix(self) -> float:
        return time.time()


class WallClock(_Wall):
    speedup = 1.0

    def now(self) -> float:
        return time.monotonic()

    def sleep_until(self, t: float) -> None:
        delay = t - self.now()
        if delay > 0:
            time.sleep(delay)

    def observe(self, time_boot_ms: int) -> None:
        pass


class VehicleClock(_Wall):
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


class SimClock:
    """Simulated time for tests and in-process runs: ``now`` and ``wall`` are the same seconds,
    moved only by ``advance`` and by the sleeps (each sleep first runs ``on_sleep(dt)``, e.g. the
    simulated autopilot and plant, for the time slept)."""

    speedup = 1.0

    def __init__(self, t0: float = 0.0, epoch: float = 1.8e9, on_sleep=None):
        self.t = t0
        self.epoch = epoch
        self.on_sleep = on_sleep

    def now(self) -> float:
        return self.t

    def wall(self) -> float:
        return self.t

    def unix(self) -> float:
        return self.epoch + self.t

    def observe(self, time_boot_ms: int) -> None:
        pass

    def advance(self, dt: float) -> None:
        if dt > 0:
            if self.on_sleep is not None:
                self.on_sleep(dt)
            self.t += dt

    def sleep(self, wall_s: float) -> None:
        self.advance(wall_s)

    def sleep_until(self, t: float) -> None:
        self.advance(t - self.t)


def wall_clock() -> WallClock:
    """The default clock of helpers called without one (``flush_before_close``, the run folders)."""
    return WallClock()


def utc_stamp(unix_s: float | None = None) -> str:
    """``2026-12-15T01-02-03``: a run folder's name (UTC; now when not given)."""
    return time.strftime("%Y-%m-%dT%H-%M-%S", time.gmtime(time.time() if unix_s is None else unix_s))
