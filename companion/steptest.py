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


def main_and_bow_thrusters(vehicle: Vehicle) -> tuple[list[int], list[int]]:
    """Indices of the thrusters pushing ahead (surge tests) and sideways (rotation tests)."""
    thrusters = [(i, a) for i, a in enumerate(vehicle.actuators) if a.kind == "thruster"]
    mains = [i for i, a in thrusters if abs(a.azimuth_deg) < 1.0]
    bows = [i for i, a in thrusters if abs(abs(a.azimuth_deg) - 90) < 1.0]
    return mains, bows


def schedule(vehicle: Vehicle, gains=DEFAULT_GAINS, surge_s: float = 60.0, yaw_s: float = 15.0,
             settle_surge_s: float = 40.0, settle_yaw_s: float = 15.0) -> list[Step]:
    mains, bows = main_and_bow_thrusters(vehicle)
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


QUIET_YAW_RATE_RAD_S = 0.01
QUIET_SURGE_M_S = 0.03


class StepTestPipeline:
    """Drop-in for ``Pipeline`` in the runtime: same tick interface, open-loop steps.  A settle
    step lasts at least its duration and then until the boat is quiet (|r| < 0.01 rad/s and
    |u| < 0.03 m/s, at most three times its duration), so every test starts from rest as the
    first-order fits assume."""

    monitored = False   # open-loop steps track no set-point: the control monitor has nothing to judge

    def __init__(self, steps: list[Step], neutral: tuple[float, ...]):
        self.steps, self._neutral = steps, neutral
        self.progress = _Progress()
        self._index = 0
        self._step_start: float | None = None

    def tick(self, nav: NavEstimate, now_s: float, dt: float):
        while self._index < len(self.steps):
            s = self.steps[self._index]
            if self._step_start is None:
                self._step_start = now_s
            elapsed = now_s - self._step_start
            quiet = abs(nav.yaw_rate_rad_s) < QUIET_YAW_RATE_RAD_S and abs(nav.surge_m_s) < QUIET_SURGE_M_S
            finished = elapsed >= s.duration_s and (s.name != "settle" or quiet or elapsed >= 3 * s.duration_s)
            if not finished:
                return Setpoint(step_name=s.name, neutral=False), s.pwm_us, {}
            self._index += 1
            self._step_start = None
        self.progress.done = True
        return Setpoint(step_name="done"), self._neutral, {}

    def neutral(self) -> tuple[float, ...]:
        return self._neutral

    def manual(self, cmd, nav, dt):
        return self._neutral

    def reset_controllers(self) -> None:
        pass


def total_duration_s(steps: list[Step]) -> float:
    """The longest the schedule can take (settle steps may stretch to three times their length)."""
    return math.fsum(s.duration_s * (3 if s.name == "settle" else 1) for s in steps)
