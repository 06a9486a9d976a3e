"""Loop scheduling: deadlines at a fixed period on the loop's clock, overruns, tick statistics.

``Scheduler.wait_next`` sleeps until the next period's deadline; a loop that was away longer
than ``overrun_periods`` periods reports it (the runtime makes it a fault), and missed ticks
are skipped instead of run in a burst.  A clock that went back (an autopilot reboot under the
vehicle clock) re-anchors the schedule.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass
class LoopStats:
    period_s: float
    ticks: int = 0
    overruns: int = 0
    tick_us: list = field(default_factory=list)
    jitter_us: list = field(default_factory=list)
    pipeline_us: list = field(default_factory=list)   # the pure pipeline's share of each commanding tick
    _last_start: float | None = None

    def record(self, start_wall: float, work_s: float) -> None:
        self.ticks += 1
        if len(self.tick_us) < 200_000:
            self.tick_us.append(work_s * 1e6)
        if self._last_start is not None:
            self.jitter_us.append(abs((start_wall - self._last_start) - self.period_s) * 1e6)
        self._last_start = start_wall

    def record_pipeline(self, work_s: float) -> None:
        if len(self.pipeline_us) < 200_000:
            self.pipeline_us.append(work_s * 1e6)

    def summary(self) -> dict:
        def pct(a, q):
            return float(np.percentile(a, q)) if a else float("nan")
        tick = {"median": pct(self.tick_us, 50), "p99": pct(self.tick_us, 99)}
        pipe = {"median": pct(self.pipeline_us, 50), "p99": pct(self.pipeline_us, 99)}
        return {"ticks": self.ticks, "overruns": self.overruns, "tick_us": tick,
                "period_jitter_us": {"median": pct(self.jitter_us, 50), "p99": pct(self.jitter_us, 99)},
                "pipeline_us": pipe,
                # what survives a slower computer: the tick in units of the pure pipeline
                "tick_over_pipeline": {k: (tick[k] / pipe[k] if pipe[k] > 0 else float("nan")) for k in tick}}


def wall_period_s(period_s: float, clock) -> float:
    return period_s / max(1e-9, getattr(clock, "speedup", 1.0))


class Scheduler:
    def __init__(self, clock, period_s: float, overrun_periods: float, stats: LoopStats):
        self.clock, self.period_s, self.overrun_periods, self.stats = clock, period_s, overrun_periods, stats
        self.start = clock.now()
        self.k = 0

    def wait_next(self) -> bool:
        """Sleep until the next deadline; True when the loop was away longer than the overrun budget."""
        clock, period = self.clock, self.period_s
        overrun = False
        self.k += 1
        deadline = self.start + self.k * period
        if deadline - clock.now() > 1.0:  # the clock went back (autopilot reboot): re-anchor
            self.start, self.k = clock.now(), 0
            deadline = self.start
        lateness = clock.now() - deadline
        if lateness > period:
            self.stats.overruns += 1
            if lateness > self.overrun_periods * period:
                overrun = True  # the loop was away: stop, release, resume as configured
            if lateness > 3 * period:  # skip the missed ticks instead of bursting
                self.k = int((clock.now() - self.start) / period) + 1
                deadline = self.start + self.k * period
        clock.sleep_until(deadline)
        return overrun
