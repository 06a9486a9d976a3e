"""From generalised command to actuator PWM: pure, with the thrust state it models carried along.

Physical vehicles (``ForceAllocator``): a weighted least-squares split of the commanded
(X, Y, N, K) over thrusters, rudders and roll actuators from the vehicle's geometry; the
weights select the DOFs the profile controls.  Thrusters slower than the target response
time are overdriven through the companion's model of their lag, and the fast ones fill
in what the slow ones do not deliver yet.  Forces become PWM through the companion's own
inverse of the thruster curve at the battery voltage (the dead band is jumped, not fed).
Identified vehicles (``PatternAllocator``): input gains applied to the step-test patterns.
Both report, per DOF, whether the command was limited (+1 / -1), for anti-windup.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from companion.config.identified import IdentifiedVehicle
from companion.config.vehicle import Vehicle
from companion.frames import RHO_WATER_KG_M3
from companion.thruster_data import (PWM_HALF_RANGE_US, PWM_MAX_US, PWM_MIN_US, PWM_NEUTRAL_US, interp,
                                     t200_curve, t200_max_thrust_n)

DOFS = ("X", "Y", "N", "K")
N_INDEX = DOFS.index("N")


@dataclass(frozen=True)
class InverseCurve:
    """Thrust (N) -> PWM (us).  Each side is monotonic; zero thrust is neutral and any non-zero
    thrust starts at the edge of the dead band, so small commands are not swallowed."""
    pos_thrust: tuple[float, ...]
    pos_pwm: tuple[float, ...]
    neg_thrust: tuple[float, ...]   # ascending (most negative first)
    neg_pwm: tuple[float, ...]
    max_forward_n: float
    max_reverse_n: float

    def pwm(self, thrust_n: float) -> float:
        if thrust_n > 1e-6:
            return _interp(thrust_n, self.pos_thrust, self.pos_pwm)
        if thrust_n < -1e-6:
            return _interp(thrust_n, self.neg_thrust, self.neg_pwm)
        return PWM_NEUTRAL_US


_interp = interp  # companion.thruster_data.interp: the plant's interpolation too


def inverse_curve(actuator, voltage_v: float) -> InverseCurve:
    if actuator.curve == "t200":
        # the inverse of the plant's own curve (one curve, companion.thruster_data.t200_curve)
        fwd, rev = t200_max_thrust_n(voltage_v)
        curve = list(zip(*t200_curve(voltage_v)))
        pos = [(p, t) for p, t in curve if t > 0]
        neg = [(p, t) for p, t in curve if t < 0]
        band_hi = min(p for p, t in curve if t == 0 and p > PWM_NEUTRAL_US)
        band_lo = max(p for p, t in curve if t == 0 and p < PWM_NEUTRAL_US)
        pos_pwm, pos_t = [band_hi] + [p for p, _ in pos], [0.0] + [t for _, t in pos]
        neg_sorted = sorted(neg, key=lambda pt: pt[1])
        neg_pwm, neg_t = [p for p, _ in neg_sorted] + [band_lo], [t for _, t in neg_sorted] + [0.0]
        return InverseCurve(tuple(pos_t), tuple(pos_pwm), tuple(neg_t), tuple(neg_pwm), fwd, rev)
    db = actuator.deadband_us
    return InverseCurve((0.0, actuator.max_forward_n), (PWM_NEUTRAL_US + db, PWM_NEUTRAL_US + PWM_HALF_RANGE_US),
                        (-actuator.max_reverse_n, 0.0), (PWM_NEUTRAL_US - PWM_HALF_RANGE_US, PWM_NEUTRAL_US - db),
                        actuator.max_forward_n, actuator.max_reverse_n)


class AllocationResult(NamedTuple):   # one per tick: a named tuple, not a frozen dataclass
    pwm_us: tuple[float, ...]
    limits: dict[str, int]              # per DOF: +1 / -1 when the achieved command fell short
    outputs: tuple[float, ...]          # thrust N / rudder rad / moment N m, as commanded
    achieved: tuple[float, float, float, float]
    applied: dict[str, float]           # per loop input: what the actuators deliver by the model (observers)


class ActuatorState(NamedTuple):
    """What the allocator carries from tick to tick, per actuator."""
    thrust: tuple[float, ...]   # the modelled output after its lag (thrust N, fin moment N m; 0 for rudders)
    demand: tuple[float, ...]   # the command low-passed over dead_zone_demand_s (0 when that is off)
    waiting_s: tuple[float, ...]   # how long a neutral thruster's small command has lasted (RUNNING: started)


# a command under the dead zone is given when its low-pass is past this share of the zone, with its sign
DEMAND_SHARE = 0.5
# ... and one past this many zones starts a neutral thruster at once, without dead_zone_start_s's wait
START_NOW_SHARE = 1.5
RUNNING = -1.0   # ActuatorState.waiting_s of a thruster that is giving thrust


def _start_wait(u: float, waited_s: float, zone: float, start_s: float, dt: float) -> tuple[float, float]:
    """(the command, the new waiting_s) for a thruster told ``u`` after the dead zone: a neutral one
    starts on a small command only once it has lasted ``start_s`` (``ForceAllocator.dead_zone_start_s``)."""
    if u == 0.0:
        return 0.0, 0.0
    if waited_s == RUNNING or start_s <= 0.0 or abs(u) >= START_NOW_SHARE * zone:
        return u, RUNNING
    waited_s += dt
    return (u, RUNNING) if waited_s >= start_s - 1e-9 else (0.0, waited_s)


SURGE_ONLY = np.array([1.0, 0.0, 0.0, 0.0])   # weights on (X, Y, N, K): the slow thrusters serve surge alone


def _largest_fitting_scale(fixed, part, lo, hi) -> float:
    """The largest s in [0, 1] with lo <= fixed + s part <= hi (0 when none fits)."""
    room = math.inf
    for f, p, low, high in zip(fixed, part, lo, hi):
        if p > 0:
            room = min(room, (high - f) / p)
        elif p < 0:
            room = min(room, (low - f) / p)
    return min(max(room, 0.0), 1.0)


def _clip(x: float, lo: float, hi: float) -> float:
    return min(max(x, lo), hi)


class ForceAllocator:
    """Pure apart from its model of the actuators' own state (thruster and fin lags), which it returns.

    The per-tick path is plain Python floats: a boat has 2-6 actuators, and numpy's cost per
    call on vectors that short is most of the work (a 50 Hz loop that sleeps between ticks
    pays it again on cold caches each time).  numpy only builds the solution matrices: once per
    DOF set when the geometry is fixed, each tick when a rudder's effect changes with speed."""

    def __init__(self, vehicle: Vehicle, response_time_s: float = 1.0, sway_weight: float = 1.0,
                 dead_zone: float = 0.0, rudder_min_speed_m_s: float = 0.0, fast_response_time_s: float = 0.0,
                 steering_priority: float = 0.5, fin_response_time_s: float = 0.0, dead_zone_demand_s: float = 0.0,
                 dead_zone_start_s: float = 0.0):
        self.vehicle = vehicle
        self.steering_priority = steering_priority
        self.rudder_min_speed_m_s = rudder_min_speed_m_s
        self.sway_weight = sway_weight
        self.response_time_s = response_time_s
        self.kinds = [a.kind for a in vehicle.actuators]
        self.curves = [inverse_curve(a, vehicle.battery.voltage_v) if a.kind == "thruster" else None
                       for a in vehicle.actuators]
        self.length_m = vehicle.hull.length_m
        cols, lo, hi = [], [], []
        for a, curve in zip(vehicle.actuators, self.curves):
            if a.kind == "thruster":
                az = math.radians(a.azimuth_deg)
                fx, fy = math.cos(az), math.sin(az)
                cols.append(((1 - a.thrust_deduction) * fx, fy, a.x_m * fy - a.y_m * fx, -a.z_m * fy))
                lo.append(-curve.max_reverse_n)
                hi.append(curve.max_forward_n)
            elif a.kind == "rudder":
                cols.append((0.0, 0.0, 0.0, 0.0))  # depends on speed: filled in each tick
                lo.append(-math.radians(a.max_angle_deg))
                hi.append(math.radians(a.max_angle_deg))
            else:
                cols.append((0.0, 0.0, 0.0, 1.0))
                lo.append(-a.max_moment_n_m)
                hi.append(a.max_moment_n_m)
        self.b_static = np.array(cols, float).T  # (4, n)
        self.lo, self.hi = np.array(lo), np.array(hi)
        # first-order lags, as the plant has them (sitl/vessel.py actuator_step): thrusters and roll
        # fins.  The fins' too: their 0.1 s is 5 ticks, and an observer told the fin moment arrives
        # at once reads the moment still to come as a disturbance (on the AUV rolling through,
        # -0.48 cos(roll) rad/s^2 with a perfect model: +-1 deg/s on 10 deg/s).  Rudders slew.
        self.lags = np.array([a.lag_s if a.kind in ("thruster", "roll_moment") else 0.0 for a in vehicle.actuators])
        # below this the thruster stays neutral (0 for rudders and fins, which have no dead band)
        self.dead_zone = np.array([dead_zone * min(h, -l) if k == "thruster" else 0.0
                                   for k, l, h in zip(self.kinds, lo, hi)])
        # ... unless the command's low-pass over dead_zone_demand_s (its persistent part: noise
        # averages out) is past half the zone with the command's sign: a steady small need (a light
        # wind's yaw moment, a calm lake's drift) is given, not left to grow to the zone's edge and
        # pulse across it (on the mu_asv's bow: 13-23 starts a second in 2 m/s across the bow)
        self.dead_zone_demand_s = dead_zone_demand_s
        # a neutral thruster starts on a small command (past the zone, under START_NOW_SHARE of it)
        # only once that command has lasted dead_zone_start_s: the sensor noise lifts the led bow's
        # command past the zone for a tick or two at a time, each a start that gives no thrust
        # (the 0.3 s T200 barely turns in 20 ms): 4.0-4.4 starts a second holding in the demo's
        # sea, 87-90 % of the time neutral, pulses of 1.5 ticks on average
        self.dead_zone_start_s = dead_zone_start_s
        self.slow = self.lags > response_time_s
        # the fast thrusters' lead: their lag shortened to fast_response_time_s (0: left as it is);
        # the roll fins' to fin_response_time_s (apart: leading a propeller as hard as the fins
        # would pass its speed loop's GPS noise on to the PWM)
        fin = np.array([k == "roll_moment" for k in self.kinds], bool)
        respond = np.where(fin, fin_response_time_s, fast_response_time_s)
        self.lead = np.where(~self.slow & (self.lags > respond) & (respond > 0.0),
                             self.lags / np.maximum(respond, 1e-9), 1.0)
        self.static_geometry = "rudder" not in self.kinds
        # the same numbers as floats, for the per-tick path
        self._lo, self._hi = tuple(self.lo.tolist()), tuple(self.hi.tolist())
        self._lags, self._dead_zone = tuple(self.lags.tolist()), tuple(self.dead_zone.tolist())
        self._lead = tuple(self.lead.tolist())
        self._has_lead = max(self._lead, default=1.0) > 1.0
        self._all = tuple(range(len(self.kinds)))
        self._slow_idx = tuple(i for i in self._all if self.slow[i])
        self._fast_idx = tuple(i for i in self._all if not self.slow[i])
        self._slow_gain = tuple(self._lags[i] / response_time_s for i in self._slow_idx)
        self._b_rows = tuple(tuple(row) for row in self.b_static.tolist())
        # per actuator set, its limits (the solve's clip), and each actuator's force -> PWM
        self._bounds = {idx: (tuple(self._lo[i] for i in idx), tuple(self._hi[i] for i in idx))
                        for idx in (self._all, self._slow_idx, self._fast_idx)}
        self._to_pwm = tuple(self._pwm_function(i) for i in self._all)
        self._cache: dict = {}
        self._decay: dict = {}
        self._weight_cache: dict = {}

    def initial_state(self) -> ActuatorState:
        zeros = (0.0,) * len(self.kinds)
        return ActuatorState(zeros, zeros, zeros)

    def _b(self, surge_m_s: float) -> np.ndarray:
        b = self.b_static.copy()
        for i, a in enumerate(self.vehicle.actuators):
            if a.kind == "rudder":
                # lift per rad: Y = -1/2 rho A C_L u|u| delta, N = x_R Y (positive delta turns to starboard)
                y = -0.5 * RHO_WATER_KG_M3 * a.area_m2 * a.lift_slope_per_rad * surge_m_s * abs(surge_m_s)
                b[:, i] = (0.0, y, a.x_m * y, 0.0)
        return b

    def _weights(self, dofs: tuple[str, ...], surge_only: bool = False) -> np.ndarray:
        """Per DOF, the weight of its error; ``surge_only``: the slow thrusters' split (surge alone)."""
        key = (dofs, surge_only)
        w = self._weight_cache.get(key)
        if w is None:
            w = self._weight_cache[key] = self._make_weights(dofs) * (SURGE_ONLY if surge_only else 1.0)
        return w

    def _make_weights(self, dofs: tuple[str, ...]) -> np.ndarray:
        scale = {"X": 1.0, "Y": self.sway_weight, "N": 1.0 / self.length_m, "K": 1.0 / self.length_m}
        return np.array([scale[d] * (1.0 if d in dofs else 1e-3) for d in DOFS])

    @staticmethod
    def _gain(b: np.ndarray, w: np.ndarray) -> tuple[tuple[float, ...], ...]:
        """Weighted least squares with a little damping: per actuator, its row of the solution
        matrix (u = gain tau)."""
        bw = w[:, None] * b
        gain = np.linalg.solve(bw.T @ bw + 1e-9 * np.eye(b.shape[1]), bw.T * w)
        return tuple(tuple(row) for row in gain.tolist())

    def _solve(self, idx, b, b_rows, w, tau, key=None) -> list[float]:
        """The least-squares split of ``tau`` over the actuators ``idx``, clipped to their limits.
        The solution matrix is cached under ``key`` when the geometry does not change (no rudder)."""
        if not idx:
            return []
        gain = self._cache.get(key) if key is not None else None
        if gain is None:
            gain = self._gain(b[:, list(idx)], w)
            if key is not None:
                self._cache[key] = gain
        t0, t1, t2, t3 = tau
        lo, hi = self._bounds[idx]
        u, fits = [], True
        for (g0, g1, g2, g3), low, high in zip(gain, lo, hi):
            x = g0 * t0 + g1 * t1 + g2 * t2 + g3 * t3
            fits = fits and not (x < low or x > high)
            u.append(x)
        if fits:
            return u
        if self.steering_priority < 1.0 and t2 != 0.0:
            u = self._yaw_shed(gain, [b_rows[N_INDEX][i] for i in idx], tau, lo, hi)
        return [_clip(x, low, high) for x, low, high in zip(u, lo, hi)]

    def _yaw_shed(self, gain, b_n, tau, lo, hi) -> list[float]:
        """Saturated: the yaw moment is scaled down until the rest fits, but to no less than
        ``steering_priority`` of the yaw authority (ArduPilot's MOT_STR_THR_MIX on a skid-steered
        boat: full steering is the actuators' whole differential).  Clipping each thruster alone
        instead spends the whole differential on yaw: a skid-steered boat turning in head seas
        then has no thrust left and is pushed astern.  The solution is linear in the scale, so
        the largest scale that fits is found in closed form; when even the floor does not fit
        beside the thrust, the thrust is cut instead (as ArduPilot scales throttle down)."""
        t0, t1, t2, t3 = tau
        a = [g0 * t0 + g1 * t1 + g3 * t3 for g0, g1, _, g3 in gain]    # tau without its yaw moment
        per_scale = [g[N_INDEX] * t2 for g in gain]
        fits = _largest_fitting_scale(a, per_scale, lo, hi)
        authority = sum(abs(bn) * min(high, -low) for bn, low, high in zip(b_n, lo, hi))
        floor = self.steering_priority * min(1.0, authority / abs(t2))
        if fits >= floor:
            return [x + fits * p for x, p in zip(a, per_scale)]
        # the steering's floor does not fit beside the rest: keep it, and cut the rest instead
        turn = [floor * p for p in per_scale]
        rest = _largest_fitting_scale(turn, a, lo, hi)
        return [t + rest * x for t, x in zip(turn, a)]

    def _decays(self, dt: float) -> tuple[float, ...]:
        decay = self._decay.get(dt)
        if decay is None:
            decay = self._decay[dt] = tuple(1.0 - math.exp(-dt / max(lag, 1e-9)) if lag > 0 else 1.0
                                            for lag in self._lags)
        return decay

    def allocate(self, tau: tuple[float, float, float, float], dofs: tuple[str, ...], surge_m_s: float,
                 state: ActuatorState, dt: float) -> tuple[AllocationResult, ActuatorState]:
        tau = (float(tau[0]), float(tau[1]), float(tau[2]), float(tau[3]))
        static = self.static_geometry   # the solution matrices are cached only while the geometry is fixed
        if static:
            b, b_rows = self.b_static, self._b_rows
        else:
            # nearly stopped (or going slow astern) the rudder is taken at the floor speed ahead
            rudder_u = surge_m_s if abs(surge_m_s) >= self.rudder_min_speed_m_s else self.rudder_min_speed_m_s
            b = self._b(rudder_u)
            b_rows = tuple(tuple(row) for row in b.tolist())
        w = self._weights(dofs)
        lo, hi, ts = self._lo, self._hi, state.thrust
        slow, fast = self._slow_idx, self._fast_idx
        decay = self._decays(dt)
        if not slow:
            u_all = self._solve(self._all, b, b_rows, w, tau, ("all", dofs) if static else None)
            u_cmd = list(u_all)
        else:
            # Slow thrusters serve surge only (a slow differential would fight the fast yaw loop):
            # solve them with the other DOFs de-weighted, then overdrive them so their modelled
            # thrust reaches the target in response_time_s; the fast ones fill in the rest.  Every
            # actuator is solved here (the slow ones alone, then the fast ones on what the slow
            # leave): a split over all of them would only be overwritten
            u_all, u_cmd = [0.0] * len(ts), [0.0] * len(ts)
            w_slow = self._weights(dofs, surge_only=True)  # min-norm: no differential
            for i, x in zip(slow, self._solve(slow, b, b_rows, w_slow, tau, ("slow", dofs) if static else None)):
                u_all[i] = x
            predicted = [0.0] * len(ts)   # the slow ones' modelled thrust after this tick
            for i, gain in zip(slow, self._slow_gain):
                u_cmd[i] = _clip(ts[i] + (u_all[i] - ts[i]) * gain, lo[i], hi[i])
                predicted[i] = ts[i] + (u_cmd[i] - ts[i]) * decay[i]
            if fast:
                key = ("fast", dofs) if static else None
                residual, rest = [], []   # tau less what the slow ones give now, and once they have arrived
                for t, row in zip(tau, b_rows):
                    slow_now = slow_arrived = 0.0
                    for i in slow:
                        slow_now += row[i] * predicted[i]
                        slow_arrived += row[i] * u_all[i]
                    residual.append(t - slow_now)
                    rest.append(t - slow_arrived)
                for i, x in zip(fast, self._solve(fast, b, b_rows, w, residual, key)):
                    u_cmd[i] = x
                # what the fast ones would give once the slow ones have arrived
                for i, x in zip(fast, self._solve(fast, b, b_rows, w, rest, key)):
                    u_all[i] = x
        lead, dead_zone, to_pwm, demand = self._lead, self._dead_zone, self._to_pwm, state.demand
        follow = dt / (self.dead_zone_demand_s + dt) if self.dead_zone_demand_s > 0.0 else 0.0
        new_state, new_demand, new_wait, pwm = [], [], [], []
        waiting, start_s = state.waiting_s, self.dead_zone_start_s
        for i, s in enumerate(ts):
            u = u_cmd[i]
            if self._has_lead:
                u = _clip(s + (u - s) * lead[i], lo[i], hi[i])
            f = demand[i] + (u - demand[i]) * follow     # stays 0 with the filter off (follow 0)
            if abs(u) < dead_zone[i] and not (u * f > 0.0 and abs(f) >= DEMAND_SHARE * dead_zone[i]):
                u = 0.0   # under the zone: dropped, unless its low-pass (the steady need) is past half of it
            u, w = _start_wait(u, waiting[i], dead_zone[i], start_s, dt)
            u_cmd[i] = u
            new_wait.append(w)
            new_state.append(s + (u - s) * decay[i])
            new_demand.append(f)
            pwm.append(to_pwm[i](u))
        new_state = ActuatorState(tuple(new_state), tuple(new_demand), tuple(new_wait))
        achieved, limits = [], {}
        for d, t, row in zip(DOFS, tau, b_rows):
            given_now = given_later = 0.0   # per DOF: what the modelled actuators give now, and once they arrive
            for bi, x, x_all in zip(row, new_state.thrust, u_all):
                given_now += bi * x
                given_later += bi * x_all
            achieved.append(given_now)
            sh = t - given_later   # the shortfall once the actuators arrive
            limits[d] = 0 if abs(sh) <= 0.02 * abs(t) + 1e-6 else (1 if sh > 0 else -1)
        achieved = tuple(achieved)
        return AllocationResult(tuple(pwm), limits, tuple(u_cmd), achieved, dict(zip(DOFS, achieved))), new_state

    def authority(self, surge_m_s: float) -> np.ndarray:
        """Per DOF, the generalised force the actuators can give either way: full stick = this."""
        b = np.abs(self._b(surge_m_s))
        return b @ np.minimum(self.hi, -self.lo)

    def _pwm_function(self, i: int):
        """Actuator i's force (N, rad, N m) -> PWM: a thruster's inverse curve, else linear to its limit."""
        if self.kinds[i] == "thruster":
            return self.curves[i].pwm
        hi = self._hi[i]
        return lambda value: PWM_NEUTRAL_US + PWM_HALF_RANGE_US * value / hi

    def neutral(self) -> tuple[float, ...]:
        return tuple(PWM_NEUTRAL_US for _ in self.kinds)


class PatternAllocator:
    """Identified vehicles: axis gain g in -1..1 -> PWM offsets 400 us x weight x g per actuator."""

    def __init__(self, vehicle: IdentifiedVehicle):
        self.vehicle = vehicle
        self.names = [a.name for a in vehicle.actuators]
        self._weights: dict[str, tuple[float, ...]] = {}

    def weights(self, axis_name: str) -> list[float]:
        """PWM offset per unit input gain on each actuator, in units of 400 us."""
        w = [0.0] * len(self.names)
        for p in getattr(self.vehicle, axis_name).pattern:
            w[self.names.index(p.actuator)] += p.weight
        return w

    def allocate(self, gains: dict[str, float]) -> AllocationResult:
        limits = {axis: 0 if -1.0 <= g <= 1.0 else (1 if g > 1 else -1) for axis, g in gains.items()}
        offsets = self._offsets(gains)
        pwm = tuple(max(PWM_MIN_US, min(PWM_MAX_US, PWM_NEUTRAL_US + o)) for o in offsets)
        applied = {axis: max(-1.0, min(1.0, g)) for axis, g in gains.items()}
        return AllocationResult(pwm, limits, offsets, (0.0, 0.0, 0.0, 0.0), applied)

    def _offsets(self, gains: dict[str, float]) -> tuple[float, ...]:
        """``offsets_us`` for one set of float gains, in floats: the same products and sums in the
        same order (numpy's cost per call on 2-6 actuators was most of the tick's allocation)."""
        out = [0.0] * len(self.names)
        for axis_name, g in gains.items():
            g = -1.0 if g < -1.0 else 1.0 if g > 1.0 else g   # np.clip's (a NaN passes through)
            w = self._weights.get(axis_name)
            if w is None:
                w = self._weights[axis_name] = tuple(self.weights(axis_name))
            for j, w_j in enumerate(w):
                out[j] = out[j] + PWM_HALF_RANGE_US * (g * w_j)
        return tuple(out)

    def offsets_us(self, gains: dict) -> np.ndarray:
        """PWM offsets (..., n_actuators) for gains that are floats or arrays of candidates."""
        out = 0.0
        for axis_name, g in gains.items():
            out = out + PWM_HALF_RANGE_US * np.multiply.outer(np.clip(g, -1.0, 1.0), self.weights(axis_name))
        return np.broadcast_to(out, np.shape(out) if np.ndim(out) else (len(self.names),))

    def neutral(self) -> tuple[float, ...]:
        return tuple(PWM_NEUTRAL_US for _ in self.names)
