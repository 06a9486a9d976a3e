"""Controller parameter files (``params/controllers/*.yaml``): schema and loader.

Sliding-mode gains follow the papers: a reaching rate ``eta`` (the gain K is derived from
it and the model's inertia, seed 000 eqs. (14)/(26), seed 001 eqs. (30)-(34)) unless ``k``
is given; a boundary layer of width ``phi`` with ``sat(S/phi)`` or ``S/(|S| + alpha)``.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from companion.config.schema import (ConfigError, choice, integer, load_yaml_file, number, parse_section,
                                     resolve_param_file, text)
from companion.names import NamedEnum


class Profile(NamedEnum):
    SURGE_HEADING = "surge-heading"
    SURGE_ROLL = "surge-roll"
    STATION_KEEPING = "station-keeping"
    WAYPOINTS = "waypoints"


PROFILES = tuple(p.value for p in Profile)
BOUNDARY = ("sat", "sigmoid")
LAWS = ("seed", "dob")
GPS_FIX = "gps_fix"                      # surge_measurement: each fix's own velocity along the heading
SURGE_MEASUREMENTS = ("filtered", GPS_FIX)
POSITION_LAW = "position"                # weathervane_law: the heading as the lateral actuator
LAW_DOC = ("dob (the default, the safe one): the disturbance observer's estimate is cancelled in the equivalent "
           "control and the model is evaluated on the reference (companion/control/disturbance.py); seed: the "
           "paper's law as written (the switching gain alone rejects what the model does not know, and its "
           "equivalent control cancels the modelled damping on the measurement: positive feedback when the "
           "boat damps less or steers harder than its file says)")


@dataclass(frozen=True, kw_only=True)
class LoopMeasurement:
    """What every SMC loop shares: its law, its disturbance observer and its wave filter."""
    law: str = choice(LAWS, default="dob", doc=LAW_DOC)
    observer_bandwidth_rad_s: float = number(0.01, 100.0, default=0.5,
                                             doc="dob: bandwidth of the disturbance observer")
    observer_order: int = integer(1, 2, default=1,
                                  doc="dob: 1 follows a steady disturbance; 2 also its rate of change (wave "
                                      "groups), at a higher noise gain")
    observer_filter_s: float = number(0.0, 5.0, default=0.0,
                                      doc="dob: first-order low-pass on the observer's estimate before it is "
                                          "cancelled (0 = none): the observer differences the measurement, so "
                                          "its estimate carries the sensor noise at the tick rate; a filter a "
                                          "few ticks long takes that out of the command without slowing the "
                                          "loop's own feedback")
    measurement_filter_s: float = number(0.0, 60.0, default=0.0,
                                         doc="first-order low-pass on the measured rate or velocity (0 = none): "
                                             "a wave filter, so the loop (and slow thrusters) do not answer "
                                             "first-order wave motion")


@dataclass(frozen=True, kw_only=True)
class SmcGains(LoopMeasurement):
    """First-order SMC on a rate (S = x - x_d)."""
    eta: float = number(0.0, 1e4, default=1.0, doc="reaching rate, units of x per s")
    k: float | None = number(0.0, 1e7, default=None, doc="switching gain in output units; default from eta")
    k_min: float = number(0.0, 1e7, default=0.0,
                          doc="floor on the switching gain from eta, output units: |eta / b| shrinks when the "
                              "model's input gain b is overestimated; 0 = none")
    phi: float = number(1e-6, 1e4, default=0.1, doc="boundary-layer width (sat) or alpha (sigmoid)")
    boundary: str = choice(BOUNDARY, default="sat")
    integral_per_s: float = number(0.0, 100.0, default=0.0,
                                   doc="integral of S added to the surface (1/s); 0 = none; frozen when saturated")
    reference_time_constant_s: float = number(0.0, 600.0, default=0.0,
                                              doc="first-order reference model for set-point steps (0 = raw step); "
                                                  "match it to slow actuators")
    prediction_s: float = number(0.0, 2.0, default=0.0,
                                 doc="dob: the loop's delay (telemetry + command, the link's round trip): the "
                                     "loop acts on its state predicted this far ahead by the model and the inputs "
                                     "already sent (a Smith predictor; physical vehicle files); 0 = none")
    coupling_filter_s: float = number(0.0, 60.0, default=0.0,
                                      doc="dob, surge: first-order low-pass on the feed-forward of the hull's "
                                          "coupling (the sway-yaw Coriolis force (m + X_vr) v r and X_rr r^2) "
                                          "before it is cancelled (0 = none): in waves v and r swing at the "
                                          "encounter frequency, which a slow drive cannot follow and its "
                                          "overdrive turns into end-to-end PWM swings; match it to the drive")


@dataclass(frozen=True, kw_only=True)
class HeadingLoop:
    gain_per_s: float = number(0.01, 20.0, default=0.5, doc="yaw-rate set-point per radian of heading error")
    max_yaw_rate_deg_s: float = number(0.1, 360.0, default=20.0)
    integral_per_s: float = number(0.0, 10.0, default=0.0,
                                   doc="integral of the heading error added to the yaw-rate set-point (1/s^2 "
                                       "per rad s): holds a heading against a steady moment; frozen while "
                                       "the set-point is saturated, bounded to the maximum rate")


@dataclass(frozen=True, kw_only=True)
class PositionSmc(LoopMeasurement):
    """Seed 002 eqs. (9)-(16) rebuilt: sigma = S11 e + S12 e_dot + integral(e)."""
    s11: float = number(1e-6, 1e4, default=2.0, doc="s")
    s12: float = number(1e-6, 1e4, default=2.0, doc="s^2")
    eta: float = number(0.0, 1e4, default=0.2)
    k: float | None = number(0.0, 1e7, default=None)
    alpha: float = number(1e-6, 1e4, default=0.5, doc="sigma/(|sigma| + alpha) boundary")
    max_speed_m_s: float = number(0.01, 20.0, default=0.5, doc="limits e_dot used in sigma far from the point")
    integral_limit_m_s: float = number(0.0, 1e4, default=20.0, doc="|integral(e)| bound, m s")


@dataclass(frozen=True, kw_only=True)
class Seed002Dps:
    """Seed 002's simple DPS (eqs. (16)-(17)) on an identified first-order model, in the paper's
    units: distance in mm (its E is in mm/s), input gains as fractions of full PWM (+-1 = +-400 us),
    heading in rad.  Defaults: the paper's GA1 set (Tables 5-6)."""
    k1: float = number(0.0, 10.0, default=1.13e-3, doc="distance switching gain, input gain")
    alpha1_mm_s: float = number(1e-9, 1e9, default=5.49e-1, doc="boundary of sigma1 = S11 e + S12 e_dot + int e")
    s11_s: float = number(1e-9, 1e4, default=6.81e-2)
    s12_s2: float = number(1e-9, 1e4, default=5.74e-4)
    k2: float = number(0.0, 1000.0, default=20.59, doc="heading switching gain, input gain")
    alpha2_rad_s: float = number(1e-9, 1e4, default=2.15e-2, doc="boundary of sigma2 = S21 (theta - theta_r) + theta_dot")
    s21_per_s: float = number(1e-9, 1e4, default=26.24)


@dataclass(frozen=True, kw_only=True)
class StationKeeping:
    law: str = choice(("position_smc", "seed002"), default="position_smc",
                      doc="position_smc: along/lateral position SMCs and the heading loop; seed002: the paper's "
                          "simple DPS (distance SMC on the main thrusters, eq. (17) on the bow thruster), "
                          "identified first-order vehicles only")
    seed002: Seed002Dps = field(default_factory=Seed002Dps)
    along: PositionSmc = field(default_factory=PositionSmc)
    lateral: PositionSmc = field(default_factory=PositionSmc)
    actuator_time_constant_s: float = number(0.05, 30.0, default=1.0,
                                             doc="slow thrusters are overdriven to respond in this time")
    fast_response_time_s: float = number(0.0, 30.0, default=0.0,
                                         doc="thrusters faster than actuator_time_constant_s but slower than "
                                             "this are led (overdriven) to respond in it; 0 = as they are")
    fin_response_time_s: float = number(0.0, 30.0, default=0.0,
                                        doc="roll fins slower than this are led (overdriven) to respond in it; "
                                            "0 = as they are")
    thruster_dead_zone: float = number(0.0, 0.2, default=0.0,
                                       doc="thrust commands below this share of a thruster's maximum stay neutral: "
                                           "a small command would jump the dead band on every sign change of "
                                           "the sensor noise and dither the thruster")
    thruster_dead_zone_demand_s: float = number(0.0, 10.0, default=0.0,
                                                doc="a command under thruster_dead_zone is still given when its "
                                                    "low-pass over this time is past half the zone with its "
                                                    "sign: the zone drops the noise, not a steady small need "
                                                    "(left to build up to the zone's edge, that pulses the "
                                                    "thruster on and off); 0 = every command under it dropped")
    thruster_dead_zone_start_s: float = number(0.0, 1.0, default=0.0,
                                               doc="a neutral thruster starts on a command past thruster_dead_zone "
                                                   "(but under 1.5 times it) only once that command has lasted this "
                                                   "long: the sensor noise lifts a small command past the zone "
                                                   "for a tick or two, each a start that gives no thrust; a "
                                                   "larger command starts it at once; 0 = at once")
    weathervane_time_constant_s: float = number(0.0, 600.0, default=0.0,
                                                doc="station keeping with the bow along the force the position "
                                                    "loops need (low-passed over this); 0 = hold the step's heading")
    weathervane_min_force_n: float = number(0.0, 1e5, default=5.0,
                                            doc="weather law: while the needed force across the "
                                                "step's heading is below this, the step's heading stays; "
                                                "position law: the weather's force at which the turn has its "
                                                "full rate (less weather turns it by (F / this)^2)")
    weathervane_law: str = choice(("weather", POSITION_LAW), default="weather",
                                  doc="weather: the bow turns towards the force that cancels the observers' "
                                      "estimates; position: it turns until the lateral position loop asks "
                                      "for no force (the heading is the lateral actuator; see profiles.py)")
    weathervane_position_gain: float = number(0.0, 1000.0, default=8.0,
                                              doc="weathervane_law position: the lateral position loop's force "
                                                  "is taken this many times over against the along force")
    weathervane_error_dead_band_m: float = number(0.0, 100.0, default=0.0,
                                                  doc="weathervane_law position: a lateral position error (its "
                                                      "2 s mean) beyond this turns the bow whatever the weather, "
                                                      "by (e / this - 1)^2, fully at twice it (the larger of this "
                                                      "and the weather's share counts); 0 = the weather's force alone")
    weathervane_fast_angle_deg: float = number(0.0, 180.0, default=0.0,
                                               doc="weathervane_law position: the turn runs (1 + angle / this) "
                                                   "times faster while the bow is far off where the lateral loop "
                                                   "wants it, so a current across the bow turns it in seconds, "
                                                   "not a minute; 0 = at 1 / weathervane_time_constant_s always")
    weathervane_reference_force_n: float = number(0.1, 1e5, default=5.0,
                                                  doc="weathervane_law position: added to the along force, so "
                                                      "that with little along force the turn stays gentle")
    rudder_min_speed_m_s: float = number(0.0, 20.0, default=1.0,
                                         doc="the allocator takes a rudder's effect (lift ~ u|u|) at no less than "
                                             "this speed: nearly stopped, dividing a moment by u^2 would throw the "
                                             "rudder hard over for any command (and propeller wash, which the "
                                             "model does not know, makes it bite there)")
    steering_priority: float = number(0.0, 1.0, default=0.5,
                                      doc="when the thrusters cannot give both, the yaw moment is cut to no less "
                                          "than this share so the thrust stays (ArduPilot's MOT_STR_THR_MIX, "
                                          "default 0.5 there too); 1 = yaw first, each thruster clipped alone")
    lateral_weight: float = number(0.0, 1.0, default=1.0,
                                   doc="allocation priority of the sway force against yaw (a bow thruster "
                                       "that also yaws the hull gets little)")


@dataclass(frozen=True, kw_only=True)
class Navigation:
    """The position filter's settings (``companion.estimation``): the GPS fixes' noise is the
    autopilot's to report (eph), the hull's motion is the controller file's to know."""
    accel_std_m_s2: float = number(0.01, 10.0, default=0.3,
                                   doc="process noise of the filter's constant-velocity model: the "
                                       "accelerations it expects; lower smooths the GPS noise out of the "
                                       "velocity and position more, at the cost of lag")


@dataclass(frozen=True, kw_only=True)
class Guidance:
    lookahead_m: float = number(0.5, 1000.0, default=8.0, doc="line-of-sight lookahead distance")
    acceptance_radius_m: float = number(0.1, 1000.0, default=3.0)
    stopping_decel_m_s2: float = number(0.0, 50.0, default=0.0,
                                        doc="a hold: here step entered under way holds where the boat stops "
                                            "braking at this (v^2 / 2a ahead along its track, as ArduPilot's "
                                            "Loiter); 0 = where the step began")
    brake_decel_m_s2: float = number(0.0, 50.0, default=0.0,
                                     doc="a hold: here step entered under way (over 0.2 m/s) first brakes on the "
                                         "speed loop, its set-point falling at this, and holds where the boat then "
                                         "comes to rest (under 0.1 m/s; its stopping point at stopping_decel_m_s2); "
                                         "0 = the hold at once")


@dataclass(frozen=True, kw_only=True)
class SafetyLimits:
    heartbeat_timeout_s: float = number(0.2, 30.0, default=1.5)
    attitude_max_age_s: float = number(0.02, 10.0, default=0.5)
    position_max_age_s: float = number(0.1, 30.0, default=1.5)
    overrun_periods: float = number(1.0, 100.0, default=3.0)
    geofence_radius_m: float = number(0.0, 1e6, default=0.0, doc="circle about home; 0 = none")
    resume_holdoff_s: float = number(0.0, 600.0, default=2.0)
    # the loops' own runaways and a sea that cannot be held (companion/monitor.py)
    spin_yaw_rate_deg_s: float = number(0.0, 720.0, default=0.0,
                                        doc="1 s mean yaw rate above this for spin_time_s is a fault; "
                                            "0 = three times heading.max_yaw_rate_deg_s (at most 180)")
    spin_time_s: float = number(0.1, 60.0, default=1.0)
    overspeed_margin_m_s: float = number(0.05, 20.0, default=0.5,
                                         doc="2 s mean surge above the set-point by this (and by half the "
                                             "set-point) for overspeed_time_s is a fault")
    overspeed_time_s: float = number(0.1, 60.0, default=2.0)
    cannot_hold_m: float = number(0.1, 1000.0, default=5.0, doc="station keeping: error that may not keep growing")
    cannot_hold_heading_deg: float = number(1.0, 180.0, default=20.0)
    cannot_hold_s: float = number(0.5, 600.0, default=5.0,
                                  doc="an error above its threshold still growing this long with the actuators "
                                      "limited: the boat cannot hold")
    on_cannot_hold: str = choice(("warn", "into_wind", "stop"), default="stop",
                                 doc="warn: STATUSTEXT only; into_wind: station keeping turns its bow to the hold "
                                     "point (into the weather); stop: a fault, the run ends")


@dataclass(frozen=True, kw_only=True)
class Engage:
    """Who puts the companion in command from the ground (``runtime.operator``, ``runtime.engage``)."""
    source: str = choice(("always", "rc", "command"), default="always",
                         doc="always: in command whenever the safety machine allows (the autopilot in MANUAL, "
                             "armed); rc: while the switch on rc_channel is up; command: after "
                             "COMMAND_LONG MAV_CMD_COMPONENT_ARM_DISARM 1 to the companion's component (191), "
                             "until ... 0. Leaving MANUAL (HOLD, RTL, a failsafe) always takes it out of command")
    rc_channel: int = integer(1, 18, default=7, doc="rc: the switch's channel (RC7 on most boat transmitters)")
    rc_on_us: float = number(900.0, 2100.0, default=1700.0, doc="rc: in command at or above this")
    rc_off_us: float = number(900.0, 2100.0, default=1300.0,
                              doc="rc: out of command at or below this; in between it stays as it was")


@dataclass(frozen=True, kw_only=True)
class Controller:
    name: str = text()
    profile: str = choice(PROFILES)
    rate_hz: float = number(10.0, 200.0, default=50.0)
    surge_measurement: str = choice(SURGE_MEASUREMENTS, default="filtered",
                                    doc="what the surge loop reads: filtered (the position filter's ground "
                                        "velocity along the heading, every loop's) or gps_fix (each GPS fix's "
                                        "own velocity along the heading at that fix, held between fixes: "
                                        "unbiased when the waves swing the heading, noisier)")
    surge: SmcGains = field(default_factory=SmcGains)
    sway: SmcGains = field(default_factory=SmcGains)
    yaw_rate: SmcGains = field(default_factory=SmcGains)
    roll_rate: SmcGains = field(default_factory=SmcGains)
    heading: HeadingLoop = field(default_factory=HeadingLoop)
    station: StationKeeping = field(default_factory=StationKeeping)
    guidance: Guidance = field(default_factory=Guidance)
    navigation: Navigation = field(default_factory=Navigation)
    safety: SafetyLimits = field(default_factory=SafetyLimits)
    engage: Engage = field(default_factory=Engage)
    source: str = text(default="")

    def __post_init__(self):
        object.__setattr__(self, "profile", Profile(self.profile))   # the file's string, as a type


CONTROLLER_DIR = Path(__file__).resolve().parents[2] / "params" / "controllers"


def load_controller(name_or_path: str | Path) -> Controller:
    p = resolve_param_file(name_or_path, CONTROLLER_DIR)
    return parse_section(Controller, load_yaml_file(p), p)


__all__ = ["Controller", "ConfigError", "load_controller", "SmcGains", "PositionSmc"]
