"""Step tests for model identification (seed 002): a schedule of open-loop PWM steps, each
ending in neutral, run through the companion's normal loop so every failsafe stays armed.

Input gain g (seed 002's "PWM (0-255) parameter" / 256) puts 1500 + 400 g us on the main
thrusters (the actuators thrusting ahead) for the surge tests, and 1500 +/- 400 g us on the
bow thruster (thrusting sideways) for the starboard / port rotation tests.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from companion.config.vehicle import Vehicle
from companion.estimation import NavEstimate
from companion.guidance import Setpoint
from companion.thruster_data import PWM_HALF_RANGE_US, PWM_NEUTRAL_US

DEFAULT_GAINS = (42 / 256, 85 / 256, 128 / 256)


@dataclass(frozen=True)
class Step:
    name: str          # e.g. "surge 0.164", "yaw+ 0.164", "settle"
    duration_s: float
    pwm_us: tuple[float, ...]


def schedule(vehicle: Vehicle, gains=DEFAULT_GAINS, surge_s: float = 60.0, yaw_s: float = 15.0,
             settle_surge_s: float = 60.0, settle_yaw_s: float = 25.0) -> list[Step]:
    mains = [i for i, a in enumerate(vehicle.actuators) if a.kind == "thruster" and abs(a.azimuth_deg) < 1.0]
    bows = [i for i, a in enumerate(vehicle.actuators) if a.kind == "thruster" and abs(abs(a.azimuth_deg) - 90) < 1.0]
    n = len(vehicle.actuators)
    neutral = tuple([PWM_NEUTRAL_US] * n)

    def pattern(idx, g):
        return tuple(PWM_NEUTRAL_US + PWM_HALF_RANGE_US * g if i in idx else PWM_NEUTRAL_US for i in range(n))

    steps: list[Step] = []
    for g in gains:
        if mains:
            steps += [Step(f"surge {g:.4f}", surge_s, pattern(mains, g)), Step("settle", settle_surge_s, neutral)]
    for g in gains:
        for sign, label in ((1.0, "yaw+"), (-1.0, "yaw-")):
            if bows:
                steps += [Step(f"{label} {g:.4f}", yaw_s, pattern(bows, sign * g)), Step("settle", settle_yaw_s, neutral)]
    return steps


@dataclass
class _Progress:
    done: bool = False


class StepTestPipeline:
    """Drop-in for ``Pipeline`` in the runtime: same tick interface, open-loop steps."""

    def __init__(self, steps: list[Step], neutral: tuple[float, ...]):
        self.steps, self._neutral = steps, neutral
        self.progress = _Progress()
        self._start: float | None = None

    def tick(self, nav: NavEstimate, now_s: float, dt: float):
        if self._start is None:
            self._start = now_s
        t = now_s - self._start
        for s in self.steps:
            if t < s.duration_s:
                return Setpoint(step_name=s.name, neutral=False), s.pwm_us, {}
            t -= s.duration_s
        self.progress.done = True
        return Setpoint(step_name="done"), self._neutral, {}

    def neutral(self) -> tuple[float, ...]:
        return self._neutral

    def manual(self, cmd, nav, dt):
        return self._neutral

    def reset_controllers(self) -> None:
        pass


def total_duration_s(steps: list[Step]) -> float:
    return math.fsum(s.duration_s for s in steps)
