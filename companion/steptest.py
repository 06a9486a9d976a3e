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
QUIET_ROLL_RATE_RAD_S = 0.01     # a gyro's noise, as for yaw


class _OpenLoopPipeline:
    """What a step test answers the runtime where a control pipeline would: its outputs are set by
    the steps, the pilot's sticks and a controller reset change nothing, and there is no set-point
    for the control monitor to judge."""
    monitored = False
    _neutral: tuple[float, ...]

    def neutral(self) -> tuple[float, ...]:
        return self._neutral

    def manual(self, cmd, nav, dt):
        return self._neutral

    def reset_controllers(self) -> None:
        pass


class StepTestPipeline(_OpenLoopPipeline):
    """Drop-in for ``Pipeline`` in the runtime: same tick interface, open-loop steps.  A settle
    step lasts at least its duration and then until the boat is quiet (|r| < 0.01 rad/s and
    |u| < 0.03 m/s, at most three times its duration), so every test starts from rest as the
    first-order fits assume."""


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



def total_duration_s(steps: list[Step]) -> float:
    """The longest the schedule can take (settle steps may stretch to three times their length)."""
    return math.fsum(s.duration_s * (3 if s.name == "settle" else 1) for s in steps)


# ----- step tests from the layout alone (issue 11): sweep, chosen gains, yaw for every layout ----
SWEEP_FIRST_GAIN = 0.0125        # 5 us: the real motorboat already does 1 m/s at 1505 us
SWEEP_OVERSHOOT = 1.2            # the sweep stops once it passes the fastest speed of interest by 20 %
SWEEP_MEASURE_FRACTION = 0.4     # a stair's speed: the mean over its last 40 %
GAIN_MERGE_FRACTION = 0.1        # chosen gains closer than 10 % are one test
SWEEP_STEADY_FRACTION = 0.03    # a stair is steady once its speed changes < 3 % (or 0.02 m/s) between two windows
SETTLE_FRACTION = 0.05           # at rest: under 5 % of the last step's top speed (or the sea's noise)


def sweep_gains(max_gain: float, first: float = SWEEP_FIRST_GAIN) -> tuple[float, ...]:
    """Doubling stairs from ``first`` up to ``max_gain`` (the last stair is ``max_gain``)."""
    out, g = [], first
    while g < max_gain * (1 - 1e-9):
        out.append(round(g, 6))
        g *= 2.0
    return tuple(out) + (round(max_gain, 6),)


def gain_for_speed(points: list[tuple[float, float]], speed_m_s: float) -> float | None:
    """The input gain that holds ``speed_m_s`` on the sweep's (gain, steady speed) points, with
    speed^2 linear in gain between them and through zero below the first (quadratic drag:
    thrust ~ gain ~ speed^2).  None when the sweep never reached that speed.  Pure."""
    pts = sorted(points)
    speeds: list[float] = []
    for _, v in pts:
        speeds.append(max(v, speeds[-1] if speeds else 0.0))
    if not pts or speed_m_s > speeds[-1]:
        return None
    g_prev, v_prev = 0.0, 0.0
    for (g, _), v in zip(pts, speeds):
        if speed_m_s <= v and v > v_prev:
            return g_prev + (speed_m_s ** 2 - v_prev ** 2) / (v ** 2 - v_prev ** 2) * (g - g_prev)
        g_prev, v_prev = g, v
    return pts[-1][0]


def choose_gains(points: list[tuple[float, float]], speeds_m_s, max_gain: float) -> tuple[float, ...]:
    """The surge steps' input gains: one per speed of interest (the sweep's interpolation), the
    top tested gain for a speed it never reached, merged when within 10 %.  Pure."""
    chosen = []
    for v in sorted(speeds_m_s):
        g = gain_for_speed(points, v)
        g = max(points)[0] if g is None else g
        chosen.append(min(max_gain, max(1e-4, round(g, 4))))
    out: list[float] = []
    for g in sorted(chosen):
        if not out or g > out[-1] * (1 + GAIN_MERGE_FRACTION):
            out.append(g)
    return tuple(out)


def sweep_stair_steady(previous_m_s, last_m_s) -> bool:
    """Two consecutive windows' mean speeds within 3 % (or 0.02 m/s) of each other.  Pure."""
    a = math.fsum(previous_m_s) / len(previous_m_s)
    b = math.fsum(last_m_s) / len(last_m_s)
    return abs(b - a) <= max(0.02, SWEEP_STEADY_FRACTION * abs(b))


@dataclass(frozen=True)
class SeaNoise:
    """What the boat does at rest in this sea (the test's first seconds): a settle step is over
    when the speed and yaw rate are back inside it, not at an absolute |u| < 0.03 m/s that wind
    never allows."""
    surge_limit_m_s: float
    yaw_rate_limit_rad_s: float
    roll_rate_limit_rad_s: float = QUIET_ROLL_RATE_RAD_S

    @classmethod
    def from_rest(cls, surge_m_s, yaw_rate_rad_s, roll_rate_rad_s=()) -> "SeaNoise":
        """Mean |x| plus 3 standard deviations of the samples at rest, and floors for a calm sea
        (a GPS velocity's noise, a gyro's)."""
        def limit(x, floor):
            x = [abs(v) for v in x] or [0.0]
            m = math.fsum(x) / len(x)
            sd = math.sqrt(math.fsum((v - m) ** 2 for v in x) / len(x))
            return max(floor, m + 3.0 * sd)
        return cls(limit(surge_m_s, QUIET_SURGE_M_S), limit(yaw_rate_rad_s, QUIET_YAW_RATE_RAD_S),
                   limit(roll_rate_rad_s, QUIET_ROLL_RATE_RAD_S))

    def quiet(self, surge_m_s, yaw_rate_rad_s, check_surge: bool = True, surge_floor_m_s: float = 0.0,
              roll_rate_rad_s=()) -> bool:
        """The windows' means inside the limits (a mean, so one wave does not end a settle).
        ``surge_floor_m_s``: a coasting hull with quadratic drag slows like 1/t and never
        reaches the sea's noise; a small fraction of the last step's speed is rest enough.
        ``roll_rate_rad_s``: a vehicle with a roll axis (a sub) is at rest once its roll RATE
        is quiet; its roll angle is not judged (a frame without a righting moment stays wherever
        the last roll step left it; the real ArduSub SITL's rights itself in ~5 s)."""
        if not surge_m_s:
            return False
        mu = abs(math.fsum(surge_m_s) / len(surge_m_s))
        mr = abs(math.fsum(yaw_rate_rad_s) / len(yaw_rate_rad_s))
        mp = abs(math.fsum(roll_rate_rad_s) / len(roll_rate_rad_s)) if len(roll_rate_rad_s) else 0.0
        return ((mu <= max(self.surge_limit_m_s, surge_floor_m_s) or not check_surge)
                and mr <= self.yaw_rate_limit_rad_s and mp <= self.roll_rate_limit_rad_s)


@dataclass(frozen=True)
class LayoutPlan:
    """The step test's settings; durations in the autopilot's seconds."""
    speeds_m_s: tuple[float, ...] = (1.0, 2.0, 3.0)
    cruise_m_s: float = 2.0
    max_gain: float = 0.5
    yaw_gains: tuple[float, ...] = (0.2, 0.4)
    baseline_s: float = 8.0
    sweep_s: float = 8.0              # each stair at least; then until its speed is steady, at most sweep_max_s
    sweep_max_s: float = 60.0
    surge_s: float = 20.0             # each surge step at least; then until steady, at most surge_max_s
    surge_max_s: float = 90.0
    yaw_s: float = 8.0
    # roll (a sub's pilot roll axis: in ArduSub's MANUAL mode, the one the companion drives, a roll
    # moment straight to the thrusters, no attitude hold): each gain both ways, at rest and at
    # cruise.  Gains that roll past the frame's righting moment: on the real ArduSub SITL's
    # Vectored frame 0.1 / 0.2 / 0.4 only heel it to 7 / 17 / 58 deg and hold there (no rate to
    # identify), 0.7 and 1.0 roll on at 60-94 and 96-121 deg/s
    roll_gains: tuple[float, ...] = (0.7, 1.0)
    roll_s: float = 6.0
    settle_min_s: float = 4.0
    settle_max_s: float = 20.0        # a settle's bound; as long as the last surge step took to be steady
    settle_long_s: float = 60.0       # (a slow drive coasts as long as it rises), up to this
    window_s: float = 2.0

    def longest_s(self, n_sweep: int, yaw_tests: int, roll_tests: int = 0) -> float:
        """An upper bound of the whole test (every settle at its bound), for the mission's length."""
        settle = self.settle_long_s
        return (self.baseline_s + n_sweep * self.sweep_max_s + settle + len(self.speeds_m_s) * (self.surge_max_s + settle)
                + yaw_tests * len(self.yaw_gains) * 2 * (self.yaw_s + settle)
                + roll_tests * len(self.roll_gains) * 2 * (self.roll_s + settle) + (3 if roll_tests else 2) * settle
                + 10.0)


BOAT_SPEEDS_M_S, BOAT_CRUISE_M_S = LayoutPlan.speeds_m_s, LayoutPlan.cruise_m_s
# a sub is slower than a boat: ArduSub's Vectored frame (the BlueROV2 class) made 0.9 m/s at input
# gain 0.4 on the real firmware's SITL, and its default mission asks 0.5 m/s
SUB_SPEEDS_M_S = (0.25, 0.5, 0.75)
SUB_CRUISE_M_S = 0.5


@dataclass
class _Segment:
    name: str
    kind: str                      # baseline, sweep, settle, surge, cruise, yaw
    gains: dict                    # axis -> input gain
    min_s: float
    max_s: float


class LayoutStepTest(_OpenLoopPipeline):
    """Drop-in for ``Pipeline`` (as ``StepTestPipeline``): the step tests of any layout, from
    the init file's patterns.  Rest at neutral (the sea's noise), a doubling sweep on the surge
    pattern, surge steps at the gains that give ``speeds_m_s``, then yaw: by the bow thruster at
    rest, by differential thrust at rest and at cruise, by rudder at cruise only (a rudder turns
    nothing without way on), then roll where the layout has a roll axis (ArduSub): each gain
    both ways at rest and at cruise.  Every step ends in neutral; settles end inside the sea's
    noise (and, with a roll axis, once the roll rate is quiet) or at their bound."""


    def __init__(self, layout, plan: LayoutPlan = LayoutPlan()):
        self.layout, self.plan = layout, plan
        self.names = [a.name for a in layout.actuators]
        self._neutral = tuple([PWM_NEUTRAL_US] * len(self.names))
        self.progress = _Progress()
        self.sweep = sweep_gains(plan.max_gain)
        self.sweep_points: list[tuple[float, float]] = []
        self.surge_gains: tuple[float, ...] = ()
        self.cruise_gain: float | None = None
        self.noise: SeaNoise | None = None
        self.segments = [_Segment("rest", "baseline", {}, plan.baseline_s, plan.baseline_s)]
        self.segments += [_Segment(f"sweep {g:.4f}", "sweep", {"surge": g}, plan.sweep_s, plan.sweep_max_s)
                          for g in self.sweep]
        self._index = 0
        self._start: float | None = None
        self._samples: list[tuple[float, float, float, float]] = []   # (t, u, r, p) of the current segment
        self._last_top_m_s = 0.0                                 # the fastest |u| of the last driven segment
        self._last_rise_s = 0.0                                  # how long the last surge step took to be steady

    # the schedule after the sweep: pure in the sweep's points
    def _plan_after_sweep(self) -> list[_Segment]:
        p, lay = self.plan, self.layout
        self.surge_gains = choose_gains(self.sweep_points, p.speeds_m_s, p.max_gain)
        g_c = gain_for_speed(self.sweep_points, p.cruise_m_s)
        self.cruise_gain = round(g_c if g_c is not None else max(self.sweep_points)[0], 4)
        settle = lambda: _Segment("settle", "settle", {}, p.settle_min_s, p.settle_max_s)  # noqa: E731
        segs = [settle()]
        for g in self.surge_gains:
            segs += [_Segment(f"surge {g:.4f}", "surge", {"surge": g}, p.surge_s, max(p.surge_s, p.surge_max_s)),
                     settle()]
        by = lay.yaw.by if lay.yaw is not None else ""
        if by in ("lateral", "differential"):       # at rest
            for g in p.yaw_gains:
                for sign, label in ((1.0, "yaw+"), (-1.0, "yaw-")):
                    segs += [_Segment(f"{label} {g:.4f}", "yaw", {"yaw": sign * g}, p.yaw_s, p.yaw_s), settle()]
        if by in ("rudder", "differential"):        # at cruise: straight until the turn has died out
            c = self.cruise_gain
            for g in p.yaw_gains:
                for sign, label in ((1.0, "yaw+"), (-1.0, "yaw-")):
                    segs += [_Segment(f"cruise {c:.4f}", "cruise", {"surge": c}, p.settle_min_s, p.settle_max_s),
                             _Segment(f"{label} {g:.4f} at {c:.4f}", "yaw", {"surge": c, "yaw": sign * g},
                                      p.yaw_s, p.yaw_s)]
            segs.append(settle())
        if lay.roll is not None:   # at rest, then at cruise (the speed surge-roll runs at)
            c = self.cruise_gain
            for at in (None, c):
                for g in p.roll_gains:
                    for sign, label in ((1.0, "roll+"), (-1.0, "roll-")):
                        name = f"{label} {g:.4f}" + (f" at {at:.4f}" if at is not None else "")
                        gains = {"roll": sign * g} if at is None else {"surge": at, "roll": sign * g}
                        if at is not None:
                            segs.append(_Segment(f"cruise {c:.4f}", "cruise", {"surge": c}, p.settle_min_s,
                                                 p.settle_max_s))
                        segs.append(_Segment(name, "roll", gains, p.roll_s, p.roll_s))
                        if at is None:
                            segs.append(settle())
            segs.append(settle())
        return segs

    def pwm(self, gains: dict) -> tuple[float, ...]:
        off = [0.0] * len(self.names)
        for axis, g in gains.items():
            for e in getattr(self.layout, axis).pattern:
                off[self.names.index(e.actuator)] += PWM_HALF_RANGE_US * e.weight * g
        return tuple(PWM_NEUTRAL_US + max(-PWM_HALF_RANGE_US, min(PWM_HALF_RANGE_US, o)) for o in off)

    def _finish(self, seg: _Segment) -> None:
        us = [u for _, u, _, _ in self._samples]
        rs = [r for _, _, r, _ in self._samples]
        if seg.kind in ("sweep", "surge", "yaw", "cruise", "roll") and us:
            self._last_top_m_s = max(abs(u) for u in us)
        if seg.kind == "surge" and self._samples:
            self._last_rise_s = self._samples[-1][0] - self._samples[0][0]
        if seg.kind == "baseline":
            self.noise = SeaNoise.from_rest(us, rs, [p for _, _, _, p in self._samples])
        elif seg.kind == "sweep":
            n = max(1, int(len(us) * SWEEP_MEASURE_FRACTION))
            v = math.fsum(us[-n:]) / n if us else 0.0
            self.sweep_points.append((seg.gains["surge"], v))
            fastest = max(self.plan.speeds_m_s + (self.plan.cruise_m_s,))
            last_sweep = self._index + 1 >= len(self.segments) or self.segments[self._index + 1].kind != "sweep"
            if v >= SWEEP_OVERSHOOT * fastest or last_sweep:
                del self.segments[self._index + 1:]
                self.segments += self._plan_after_sweep()

    def _done(self, seg: _Segment, elapsed: float) -> bool:
        if elapsed < seg.min_s:
            return False
        max_s = seg.max_s
        if seg.kind == "settle":
            max_s = min(self.plan.settle_long_s, max(seg.max_s, self._last_rise_s))
        if seg.kind not in ("settle", "cruise", "sweep", "surge") or elapsed >= max_s:
            return True
        t_end = self._samples[-1][0] if self._samples else 0.0
        if seg.kind in ("sweep", "surge"):
            # a slow drive (the mu_asv's, tau ~10 s) needs longer stairs and steps than a planing hull
            # (~1 s): the two windows grow with the step (a quarter of it each), so a first-order
            # rise is judged steady at ~3.4 tau, 97 % of the way, whatever tau is
            w = max(self.plan.window_s, elapsed / 4.0)
            last = [u for t, u, _, _ in self._samples if t >= t_end - w]
            prev = [u for t, u, _, _ in self._samples if t_end - 2 * w <= t < t_end - w]
            return bool(last and prev) and sweep_stair_steady(prev, last)
        win = [(u, r, p) for t, u, r, p in self._samples if t >= t_end - self.plan.window_s]
        noise = self.noise or SeaNoise(QUIET_SURGE_M_S, QUIET_YAW_RATE_RAD_S)
        # with a roll axis, rest is also a quiet roll rate (the roll angle may stay wound up)
        rolls = [p for _, _, p in win] if self.layout.roll is not None else ()
        return noise.quiet([u for u, _, _ in win], [r for _, r, _ in win], check_surge=seg.kind == "settle",
                           surge_floor_m_s=SETTLE_FRACTION * self._last_top_m_s, roll_rate_rad_s=rolls)

    def tick(self, nav: NavEstimate, now_s: float, dt: float):
        while self._index < len(self.segments):
            seg = self.segments[self._index]
            if self._start is None:
                self._start, self._samples = now_s, []
            self._samples.append((now_s, nav.surge_m_s, nav.yaw_rate_rad_s, nav.roll_rate_rad_s))
            if not self._done(seg, now_s - self._start):
                return Setpoint(step_name=seg.name, neutral=False), self.pwm(seg.gains), {}
            self._finish(seg)
            self._index += 1
            self._start = None
        self.progress.done = True
        return Setpoint(step_name="done"), self._neutral, {}

