"""Control profiles: which SMC loops run for a vehicle and what they command.  Pure.

surge-heading  boat on ArduPilot Rover: surge-rate SMC + heading loop over a yaw-rate SMC
surge-roll     AUV on ArduSub: surge-rate SMC + roll-rate SMC (seed 000)
station-keeping  hold a point and a heading: position SMCs along and across the hull (seed 002)
waypoints      line-of-sight guidance feeding surge-heading

Physical models command generalised forces (N, N m) for the force allocator; identified
first-order models command normalised input gains for the step-test patterns.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

from companion.config.controller import GPS_FIX, POSITION_LAW, Controller
from companion.control import seed002
from companion.control.disturbance import observe, observe_with_rate, predict
from companion.control.smc import SmcDiagnostics, heading_to_yaw_rate, position_smc, rate_smc
from companion.estimation import NavEstimate
from companion.frames import ned_to_body, wrap_pi
from companion.frozen import evolve
from companion.guidance import Setpoint
from companion.names import NamedEnum
from companion.vehicle_model import FirstOrderModel, PhysicalModel

LOOPS = ("surge", "yaw_rate", "roll_rate", "along", "lateral", "distance_mm_s", "heading")


class CommandKind(NamedEnum):
    FORCE = "force"        # generalised forces tau on dofs (the allocator)
    GAIN = "gain"          # input gains per axis (identified first-order vehicles)
    NEUTRAL = "neutral"


@dataclass(frozen=True)
class Command:
    kind: CommandKind                           # given as the enum or its value ("force", "gain", "neutral")
    tau: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
    dofs: tuple[str, ...] = ()
    gains: dict[str, float] = field(default_factory=dict)

    def __post_init__(self):
        if type(self.kind) is not CommandKind:   # the loops pass the enum itself: nothing to convert
            object.__setattr__(self, "kind", CommandKind(self.kind))


@dataclass(frozen=True)
class ControlInternal:
    integrals: dict[str, float] = field(default_factory=lambda: {k: 0.0 for k in LOOPS})
    limits: dict[str, int] = field(default_factory=dict)   # from the allocator, previous tick
    yaw_sign: float = 1.0
    roll_sign: float = 1.0                                 # which direction's identified roll E the loop uses
    surge_ref: float | None = None                         # reference model state (m/s)
    filtered: dict[str, float] = field(default_factory=dict)  # low-passed measurements
    applied: dict[str, float] = field(default_factory=dict)   # from the allocator, previous tick
    observers: dict[str, tuple] = field(default_factory=dict)  # loop -> (d, d rate, last x, filtered output)
    inputs: dict[str, tuple] = field(default_factory=dict)  # loop -> applied inputs in flight (oldest first)


DOB = "dob"


def _disturbance(name: str, g, x: float, model_rate: float, internal: ControlInternal, dt: float,
                 store: dict[str, tuple], takes_over: str | None = None) -> float:
    """The observer's estimate for one loop (0 for the seed laws); ``model_rate`` = f(x) + b u_applied;
    ``g``: the loop's gains (law, observer bandwidth, order and the filter on its estimate).
    ``takes_over``: the loop this one replaces on the same axis (the surge loop, for the along
    position loop of a hold entered under way): starting, it takes that loop's estimate, the same
    acceleration along the hull, instead of 0.  From 0 the wind set the mu_asv back 0.3 m/s after
    braking to a hold while the estimate built up (within 0.5 m of the point 32 s after the hold
    began instead of 12-14 s)."""
    if g.law != DOB:
        return 0.0
    start = internal.observers.get(takes_over, (0.0,))[0] if takes_over is not None else 0.0
    d, rate, x_prev, smooth = internal.observers.get(name, (start, 0.0, None, None))
    if g.observer_order == 2:   # follows a disturbance that changes (wave groups), predicted a tick ahead
        d, rate = observe_with_rate(d, rate, x, x_prev, model_rate, dt, g.observer_bandwidth_rad_s)
        out = predict(d, rate, dt)
    else:
        d = observe(d, x, x_prev, model_rate, dt, g.observer_bandwidth_rad_s)
        out = d
    if g.observer_filter_s > 0.0:   # the tick-rate noise of the differenced measurement, not the loop
        out = out if smooth is None else smooth + (1.0 - math.exp(-dt / g.observer_filter_s)) * (out - smooth)
    store[name] = (d, rate, x, out)
    return out


def _in_flight(name: str, g, applied_now, internal: ControlInternal, dt: float, store: dict[str, tuple]) -> tuple:
    """The loop's inputs over its prediction horizon: (those the measurement does not show yet,
    oldest first; the one it does show, for the observer).  The measurement is older than the
    tick by the telemetry delay and the command acts later by the command delay, so the inputs
    of the last ``prediction_s`` (the round trip) act between the two."""
    n = int(round(g.prediction_s / dt)) if g.law == DOB and g.prediction_s > 0.0 and dt > 0.0 else 0
    if n == 0:
        return (), applied_now
    hist = (internal.inputs.get(name, ()) + (applied_now,))[-(n + 1):]
    store[name] = hist
    return hist[1:], hist[0]


def _filtered(name: str, value: float, time_constant_s: float, internal: ControlInternal, dt: float,
              store: dict[str, float]) -> float:
    if time_constant_s <= 0.0:
        return value
    prev = internal.filtered.get(name, value)
    out = prev + (value - prev) * (dt / (time_constant_s + dt))
    store[name] = out
    return out


def _surge_reference(cfg: Controller, nav: NavEstimate, sp_surge: float, internal: ControlInternal,
                     dt: float) -> tuple[float, float]:
    """First-order reference model: (reference, its derivative for feed-forward)."""
    tc = cfg.surge.reference_time_constant_s
    if tc <= 0.0:
        return sp_surge, 0.0
    ref = internal.surge_ref if internal.surge_ref is not None else nav.surge_m_s
    ref_dot = (sp_surge - ref) / tc
    return ref + ref_dot * dt, ref_dot


def _limit(internal: ControlInternal, key: str) -> int:
    return internal.limits.get(key, 0)


_DIAG_KEYS = {name: (f"{name}_s", f"{name}_sigma", f"{name}_eq", f"{name}_sw", f"{name}_sp") for name in LOOPS}


def _diag(out: dict, name: str, d: SmcDiagnostics, setpoint: float | None = None) -> None:
    k_s, k_sigma, k_eq, k_sw, k_sp = _DIAG_KEYS[name]   # the log's column names, built once
    out[k_s] = d.s
    out[k_sigma] = d.surface
    out[k_eq] = d.equivalent
    out[k_sw] = d.switching
    if setpoint is not None:
        out[k_sp] = setpoint


def control(profile: str, model, cfg: Controller, nav: NavEstimate, sp: Setpoint, internal: ControlInternal,
            dt: float) -> tuple[Command, ControlInternal, dict[str, float]]:
    if sp.neutral:
        return Command(CommandKind.NEUTRAL), internal, {}
    if isinstance(model, FirstOrderModel):
        return _identified(profile, model, cfg, nav, sp, internal, dt)
    return _physical(profile, model, cfg, nav, sp, internal, dt)


def _yaw_rate_setpoint(cfg: Controller, nav: NavEstimate, sp: Setpoint, ints: dict[str, float], dt: float) -> float:
    h = cfg.heading
    r_d, ints["heading"] = heading_to_yaw_rate(nav.heading_rad, sp.heading_rad, h.gain_per_s,
                                               math.radians(h.max_yaw_rate_deg_s), ints["heading"], h.integral_per_s,
                                               dt, sp.heading_rate_rad_s)
    return r_d


WEATHER_FORCE_FILTER_S = 2.0   # the needed force, low-passed so first-order wave forces do not turn the bow


def _weathervane(st, sp: Setpoint, force_x: float, force_y: float, internal: ControlInternal, dt: float,
                 store: dict[str, float]) -> Setpoint:
    """Weathervaning: a boat that pushes sideways only weakly (a bow thruster that also yaws it)
    holds station with its bow into the weather, not on a fixed heading, so that the strong main
    drive does the work whatever way wind, waves and current come from (weather-optimal
    positioning, Fossen and Strand, Automatica 37(5), 2001).  ``force_x, force_y``: the body-frame
    force that cancels the observers' estimates (the weather alone: the position corrections
    would turn the bow with every metre of error).  The held heading turns towards that force at
    (its angle off the bow) / ``weathervane_time_constant_s``, which settles where the force is
    dead ahead.  Pointing the bow straight at the force instead is unstable: on a long hull the
    weather's force is mostly sideways, so it points further off than the weather itself.  While
    the force across the bow stays under ``weathervane_min_force_n`` (what the lateral thruster
    holds without help) the heading stays."""
    fx = _filtered("weather_x", force_x, WEATHER_FORCE_FILTER_S, internal, dt, store)
    fy = _filtered("weather_y", force_y, WEATHER_FORCE_FILTER_S, internal, dt, store)
    step = float(sp.step_index)
    held = internal.filtered.get("weather_heading") if internal.filtered.get("weather_step") == step else None
    held = sp.heading_rad if held is None else held
    if abs(fy) >= st.weathervane_min_force_n:
        held = wrap_pi(held + dt * math.atan2(fy, fx) / st.weathervane_time_constant_s)
    store["weather_heading"], store["weather_step"] = held, step
    return evolve(sp, heading_rad=held)


WEATHERVANE_SIGN_HYSTERESIS_N = 1.0   # the along force must pass this the other way before bow and stern swap roles


def _weathervane_on_position(st, sp: Setpoint, along_n: float, lateral_n: float, weather_n: tuple[float, float],
                             lateral_error_m: float, internal: ControlInternal, dt: float,
                             store: dict[str, float]) -> Setpoint:
    """Weathervaning as the lateral actuator: a hull that pushes sideways only weakly (the mu_asv's
    bow thruster also yaws it, and its mains serve surge alone) moves sideways by turning its
    strong along force.  The held heading turns at

        psi_dot = a (1 + |a| / A) / T,    a = atan2(G Y_pos sgn(X), |X| + F_ref)

    with Y_pos the lateral position loop's correction (its PD and switching terms, without the
    weather it cancels), X the along loop's whole command, G ``weathervane_position_gain``, F_ref
    ``weathervane_reference_force_n``, T ``weathervane_time_constant_s`` and A
    ``weathervane_fast_angle_deg`` (0: the factor is left out; far off, a up to 90 deg, the turn
    runs faster, while near its rest it keeps T's slow pace against the noise), times
    min(1, max(|F_w| / ``weathervane_min_force_n``, |e_y| / E - 1))^2 with F_w the weather's force
    (``weather_n``, body frame, what the observers estimate), e_y the lateral position error (2 s
    mean) and E ``weathervane_error_dead_band_m`` (0: that term is left out).  The held heading's
    rate goes with it (``Setpoint.heading_rate_rad_s``: the heading loop's feed-forward).  It rests only where
    the lateral loop asks for nothing: on the point, with the bow (or the stern, sgn(X)) where the
    weather needs no force across it, i.e. integral action on the lateral error through the
    heading, the lateral velocity in Y_pos its damping.  Turning towards the weather's force
    itself (``weathervane_law: weather``) instead rests where that force is balanced, wherever the
    boat has drifted to, and below its threshold not at all: across a 0.1 m/s current p95 4.4-7.6 m.
    sgn(X): whichever end the drive already pushes towards takes the weather (the swap needs the
    along force past WEATHERVANE_SIGN_HYSTERESIS_N the other way), so a current from astern is held
    stern-on rather than turned through beam-on."""
    fx = _filtered("weather_x", along_n, WEATHER_FORCE_FILTER_S, internal, dt, store)
    fy = _filtered("weather_y", st.weathervane_position_gain * lateral_n, WEATHER_FORCE_FILTER_S, internal, dt, store)
    step = float(sp.step_index)
    same_step = internal.filtered.get("weather_step") == step
    held = internal.filtered.get("weather_heading") if same_step else None
    held = sp.heading_rad if held is None else held
    sign = internal.filtered.get("weather_sign", 1.0) if same_step else 1.0
    if fx * sign < -WEATHERVANE_SIGN_HYSTERESIS_N:
        sign = -sign
    # in light weather the heading matters little and the lateral loop's correction is mostly GPS
    # noise: integrated at full rate it walked the calm-water heading 50-180 deg in 150 s
    weather = _filtered("weather_f", math.hypot(*weather_n), WEATHER_FORCE_FILTER_S, internal, dt, store)
    share = weather / st.weathervane_min_force_n if st.weathervane_min_force_n > 0.0 else 1.0
    if st.weathervane_error_dead_band_m > 0.0:
        # ... but a lateral error beyond what GPS noise makes in calm water (p95 0.27-0.37 m) is no
        # noise: a weak current under the weather threshold (campaign case 168, 0.03 m/s across the
        # bow in 0.8 m/s wind) drifted the boat 3.4 m while the heading barely turned
        error = _filtered("weather_e", lateral_error_m, WEATHER_FORCE_FILTER_S, internal, dt, store)
        share = max(share, abs(error) / st.weathervane_error_dead_band_m - 1.0)
    authority = min(1.0, share) ** 2
    angle = math.atan2(sign * fy, abs(fx) + st.weathervane_reference_force_n)
    rate = authority * angle / st.weathervane_time_constant_s
    if st.weathervane_fast_angle_deg > 0.0:
        # far off (a current across the bow at the start: up to 90 deg) the bow turns faster: at
        # 1 / T alone a 0.4 m/s current drifted the boat 5-7 m before the mains faced it
        rate *= 1.0 + abs(angle) / math.radians(st.weathervane_fast_angle_deg)
    held = wrap_pi(held + dt * rate)
    store["weather_heading"], store["weather_step"], store["weather_sign"] = held, step, sign
    return evolve(sp, heading_rad=held, heading_rate_rad_s=rate)


def _surge_measured(cfg: Controller, nav: NavEstimate) -> float:
    """The surge loop's measurement (the controller's ``surge_measurement``)."""
    if cfg.surge_measurement == GPS_FIX and nav.fix_surge_m_s is not None:
        return nav.fix_surge_m_s
    return nav.surge_m_s


def _physical(profile, m: PhysicalModel, cfg, nav, sp, internal, dt):
    (u, v), r = nav.body_velocity(), nav.yaw_rate_rad_s
    ints = dict(internal.integrals)
    diag: dict[str, float] = {}
    filt: dict[str, float] = {}
    surge_ref = None
    x_cmd = y_cmd = n_cmd = k_cmd = 0.0
    dofs: list[str] = []
    obs: dict[str, tuple] = {}
    flight: dict[str, tuple] = {}
    applied = internal.applied
    a_x, a_y, a_n = applied.get("X", 0.0), applied.get("Y", 0.0), applied.get("N", 0.0)
    if profile == "station-keeping" and sp.hold_north_m is not None:
        en, ee = nav.north_m - sp.hold_north_m, nav.east_m - sp.hold_east_m
        e_x, e_y = ned_to_body(en, ee, nav.heading_rad)
        # unfiltered here: a low-pass inside the position loop costs more phase than the waves do
        g = cfg.station.along
        uf = _filtered("along", u, g.measurement_filter_s, internal, dt, filt)
        f_x = m.surge_terms(uf, v, r) / m.m11
        d_x = _disturbance("along", g, uf, f_x + a_x / m.m11, internal, dt, obs, takes_over="surge")
        # dob: the hull's own damping is left to damp (the reference velocity is 0), not cancelled
        x_cmd, ints["along"], d = position_smc(e_x, uf, 0.0 if g.law == DOB else f_x, 1.0 / m.m11, g, ints["along"],
                                               dt, _limit(internal, "X"), d_x)
        _diag(diag, "along", d)
        diag["along_d"] = d_x
        g = cfg.station.lateral
        vf = _filtered("lateral", v, g.measurement_filter_s, internal, dt, filt)
        sway, yaw = m.sway_yaw_terms(uf, vf, r)
        f_y = m.t2 * sway + m.t3 * yaw
        d_y = _disturbance("lateral", g, vf, f_y + m.t2 * a_y + m.t3 * a_n,
                           internal, dt, obs)
        y_cmd, ints["lateral"], d = position_smc(e_y, vf, 0.0 if g.law == DOB else f_y, m.t2, g, ints["lateral"], dt,
                                                 _limit(internal, "Y"), d_y)
        _diag(diag, "lateral", d)
        diag["lateral_d"] = d_y
        dofs += ["X", "Y"]
        if cfg.station.weathervane_time_constant_s > 0.0 and cfg.station.weathervane_law == POSITION_LAW:
            # the lateral loop's own correction: its command less the weather force it cancels
            sp = _weathervane_on_position(cfg.station, sp, x_cmd, y_cmd + d_y / m.t2, (m.m11 * d_x, d_y / m.t2),
                                          e_y, internal, dt, filt)
            diag["weather_heading"] = sp.heading_rad
        elif cfg.station.weathervane_time_constant_s > 0.0:   # the force that cancels the weather
            sp = _weathervane(cfg.station, sp, -m.m11 * d_x, -d_y / m.t2, internal, dt, filt)
            diag["weather_heading"] = sp.heading_rad
    elif sp.surge_m_s is not None:
        g = cfg.surge
        uf = _filtered("surge", _surge_measured(cfg, nav), g.measurement_filter_s, internal, dt, filt)
        ref, ref_dot = _surge_reference(cfg, nav, sp.surge_m_s, internal, dt)
        surge_ref = ref
        pending, seen_x = _in_flight("surge", g, a_x, internal, dt, flight)
        f = m.surge_terms(uf, v, r) / m.m11
        # the input through the measurement's own filter: unfiltered, the model's answer to a change of
        # thrust leads the filtered speed by the filter's time, and the observer reads the lead as a
        # disturbance (the mains' changes in waves: campaign speed steps 56 -> 58 of 67 with it)
        s_in = _filtered("surge_input", seen_x, g.measurement_filter_s, internal, dt, filt)
        d_u = _disturbance("surge", g, uf, f + s_in / m.m11, internal, dt, obs)
        for x_n in pending:   # Smith predictor: the speed when this command acts
            uf = uf + dt * ((m.surge_terms(uf, v, r) + x_n) / m.m11 + d_u)
        if g.law == DOB:  # the model on the reference: feed-forward, no feedback of the measurement through it
            drag = m.surge_terms(ref, 0.0, 0.0)
            # the coupling (v r, r^2) at the drive's pace: its wave-frequency part is not the drive's to follow
            coupling = _filtered("surge_coupling", m.surge_terms(ref, v, r) - drag, g.coupling_filter_s,
                                 internal, dt, filt)
            f = (drag + coupling) / m.m11
        x_cmd, ints["surge"], d = rate_smc(uf, ref, f, 1.0 / m.m11, g, ints["surge"], dt, x_d_dot=ref_dot,
                                           limit=_limit(internal, "X"), disturbance=d_u)
        _diag(diag, "surge", d, ref)
        diag["surge_d"] = d_u
        dofs.append("X")
    if sp.heading_rad is not None and "yaw" in m.vehicle.dofs:
        r_d = _yaw_rate_setpoint(cfg, nav, sp, ints, dt)
        g = cfg.yaw_rate
        r = _filtered("yaw_rate", r, g.measurement_filter_s, internal, dt, filt)
        pending, (seen_y, seen_n) = _in_flight("yaw_rate", g, (a_y, a_n), internal, dt, flight)
        sway, yaw = m.sway_yaw_terms(u, v, r)
        f = m.t4 * sway + m.t5 * yaw
        d_r = _disturbance("yaw_rate", g, r, f + m.t5 * seen_n + m.t4 * seen_y,
                           internal, dt, obs)
        for y_n, n_n_m in pending:   # Smith predictor: the yaw rate when this command acts
            sway, yaw = m.sway_yaw_terms(u, v, r)
            r = r + dt * (m.t4 * sway + m.t5 * yaw + m.t5 * n_n_m + m.t4 * y_n + d_r)
        if g.law == DOB:
            sway, yaw = m.sway_yaw_terms(u, v, r_d)
            f = m.t4 * sway + m.t5 * yaw
        n_cmd, ints["yaw_rate"], d = rate_smc(r, r_d, f, m.t5, g, ints["yaw_rate"], dt,
                                              limit=_limit(internal, "N"), disturbance=d_r)
        _diag(diag, "yaw_rate", d, r_d)
        diag["yaw_rate_d"] = d_r
        diag["heading_sp"] = sp.heading_rad
        dofs.append("N")
    if profile == "surge-roll" and sp.roll_rate_rad_s is not None:
        g, p, phi = cfg.roll_rate, nav.roll_rate_rad_s, nav.roll_rad
        pending, seen = _in_flight("roll_rate", g, applied.get("K", 0.0), internal, dt, flight)
        f = m.roll_terms(phi, p) / m.m44
        d_p = _disturbance("roll_rate", g, p, f + seen / m.m44, internal, dt, obs)
        # observer_order 2 also estimates d's rate: rolling through, a fin weaker than the file's
        # leaves d = -(1 - thrust) K / m44, which turns with sin(roll) once a revolution (6 rad/s^2
        # at 14 % weaker), so d is carried along the horizon at that rate, not held at its value
        # for the first tick (held: 0.35 deg/s of prediction error, in phase with cos(roll))
        d_rate = obs.get("roll_rate", (0.0, 0.0))[1]
        for k_n_m in pending:   # Smith predictor: the roll and its rate when this command acts
            # the model at the END of each tick, as the observer takes it (f at the newest
            # measurement): d_p carries the rest of the tick's rate.  At the start instead the
            # restoring moment's change over a tick is counted twice per tick, 6 times over the
            # horizon: rolling through at 10 deg/s, +-0.9 deg/s in phase with cos(roll)
            phi = phi + p * dt
            p = p + dt * (m.roll_terms(phi, p) / m.m44 + k_n_m / m.m44 + d_p)
            d_p += d_rate * dt
        if g.law == DOB:   # the same convention for the tick this command acts over: the model at its end
            f = m.roll_terms(phi + dt * sp.roll_rate_rad_s, sp.roll_rate_rad_s) / m.m44
        k_cmd, ints["roll_rate"], d = rate_smc(p, sp.roll_rate_rad_s, f, 1.0 / m.m44, g, ints["roll_rate"], dt,
                                               limit=_limit(internal, "K"), disturbance=d_p)
        _diag(diag, "roll_rate", d, sp.roll_rate_rad_s)
        dofs.append("K")
    cmd = Command(CommandKind.FORCE, (x_cmd, y_cmd, n_cmd, k_cmd), tuple(dofs))
    return cmd, evolve(internal, integrals=ints, surge_ref=surge_ref, filtered=filt, observers=obs,
                        inputs=flight), diag


def _held_sign(sign: float, setpoint: float) -> float:
    """The direction whose identified E and tau a rate loop uses: the set-point's, held through a
    zero set-point so the pair does not flip with the noise."""
    return sign if abs(setpoint) <= 1e-3 else (1.0 if setpoint > 0 else -1.0)


def _first_order_rate(loop: str, output: str, g, x: float, x_d: float, e_gain: float, tau: float,
                      ints: dict[str, float], internal: ControlInternal, dt: float, obs: dict, diag: dict,
                      x_d_dot: float = 0.0) -> tuple[float, float]:
    """Seed 000's rate SMC on seed 002's identified first-order lag x_dot = (E g - x) / tau, the
    input gain ``output`` (surge, yaw, roll): returns (its gain, the observer's disturbance).
    dob: -x_d/tau is the feed-forward; the seed law's -x/tau feeds the measured rate back through
    1/E, which runs away once E is underestimated (issue 11: a 2 m/s step at 4.6 m/s, a 50 deg/s
    roll).  Writes the loop's integral into ``ints`` and its diagnostics into ``diag``."""
    d_x = _disturbance(loop, g, x, (e_gain * internal.applied.get(output, 0.0) - x) / tau, internal, dt, obs)
    u, ints[loop], d = rate_smc(x, x_d, -(x_d if g.law == DOB else x) / tau, e_gain / tau, g, ints[loop], dt,
                                x_d_dot=x_d_dot, limit=_limit(internal, output), disturbance=d_x)
    _diag(diag, loop, d, x_d)
    return u, d_x


def _identified(profile, m: FirstOrderModel, cfg, nav, sp, internal, dt):
    ints = dict(internal.integrals)
    diag: dict[str, float] = {}
    gains: dict[str, float] = {}
    filt: dict[str, float] = {}
    surge_ref = None
    u, r = nav.surge_m_s, nav.yaw_rate_rad_s
    if profile == "station-keeping" and sp.hold_north_m is not None and cfg.station.law == "seed002":
        return _seed002_dps(m, cfg.station.seed002, nav, sp, internal, dt)
    obs: dict[str, tuple] = {}
    applied = internal.applied
    if profile == "station-keeping" and sp.hold_north_m is not None:
        e_x, _ = ned_to_body(nav.north_m - sp.hold_north_m, nav.east_m - sp.hold_east_m, nav.heading_rad)
        e_gain, tau = m.gain_and_tau("surge", -e_x)
        g = cfg.station.along
        d_x = _disturbance("along", g, u,
                           (e_gain * applied.get("surge", 0.0) - u) / tau, internal, dt, obs)
        gains["surge"], ints["along"], d = position_smc(e_x, u, 0.0 if g.law == DOB else -u / tau, e_gain / tau, g,
                                                        ints["along"], dt, _limit(internal, "surge"), d_x)
        _diag(diag, "along", d)
    elif sp.surge_m_s is not None:
        e_gain, tau = m.gain_and_tau("surge", sp.surge_m_s)
        ref, ref_dot = _surge_reference(cfg, nav, sp.surge_m_s, internal, dt)
        surge_ref = ref
        g = cfg.surge
        u = _filtered("surge", _surge_measured(cfg, nav), g.measurement_filter_s, internal, dt, filt)
        gains["surge"], d_u = _first_order_rate("surge", "surge", g, u, ref, e_gain, tau, ints, internal, dt, obs,
                                                diag, ref_dot)
        diag["surge_d"] = d_u
    yaw_sign = internal.yaw_sign
    if sp.heading_rad is not None and m.vehicle.yaw is not None:
        r_d = _yaw_rate_setpoint(cfg, nav, sp, ints, dt)
        yaw_sign = _held_sign(yaw_sign, r_d)
        e_gain, tau = m.yaw_gain_and_tau(yaw_sign, u)
        gains["yaw"], diag["yaw_rate_d"] = _first_order_rate("yaw_rate", "yaw", cfg.yaw_rate, r, r_d, e_gain, tau,
                                                             ints, internal, dt, obs, diag)
        diag["heading_sp"] = sp.heading_rad
    roll_sign = internal.roll_sign
    if profile == "surge-roll" and sp.roll_rate_rad_s is not None and m.vehicle.roll is not None:
        # seed 002's first-order lag on the roll rate, p_dot = (E g - p) / tau (eq. (7) fitted per
        # direction), with seed 000 eq. (26)'s rate SMC on it; the direction's E is the set-point's
        p_d = sp.roll_rate_rad_s
        roll_sign = _held_sign(roll_sign, p_d)
        e_gain, tau = m.gain_and_tau("roll", roll_sign)
        g = cfg.roll_rate
        p = _filtered("roll_rate", nav.roll_rate_rad_s, g.measurement_filter_s, internal, dt, filt)
        gains["roll"], diag["roll_rate_d"] = _first_order_rate("roll_rate", "roll", g, p, p_d, e_gain, tau, ints,
                                                               internal, dt, obs, diag)
    return Command(CommandKind.GAIN, gains=gains), evolve(internal, integrals=ints, yaw_sign=yaw_sign,
                                                          roll_sign=roll_sign, surge_ref=surge_ref, filtered=filt,
                                                          observers=obs), diag


def _seed002_dps(m: FirstOrderModel, g, nav, sp, internal, dt):
    """Seed 002's simple DPS: distance along the hull on the main thrusters, eq. (17) on the bow."""
    ints = dict(internal.integrals)
    e_x, _ = ned_to_body(nav.north_m - sp.hold_north_m, nav.east_m - sp.hold_east_m, nav.heading_rad)
    s = m.vehicle.surge
    u1, z, sigma1 = seed002.distance_smc(
        e_x, nav.surge_m_s, ints["distance_mm_s"], s.e_positive_per_gain, s.tau_positive_s, s.e_negative_per_gain,
        s.tau_negative_s, g.k1, g.alpha1_mm_s, g.s11_s, g.s12_s2, dt)
    ints["distance_mm_s"] = float(z)
    gains = {"surge": float(u1)}
    diag = {"distance_e": float(e_x), "distance_sigma": float(sigma1)}
    if sp.heading_rad is not None and m.vehicle.yaw is not None:
        u2, sigma2 = seed002.heading_smc(nav.heading_rad - sp.heading_rad, nav.yaw_rate_rad_s, g.k2,
                                         g.alpha2_rad_s, g.s21_per_s)
        gains["yaw"] = float(u2)
        diag.update(heading_sigma=float(sigma2), heading_sp=sp.heading_rad)
    return Command(CommandKind.GAIN, gains=gains), evolve(internal, integrals=ints), diag
