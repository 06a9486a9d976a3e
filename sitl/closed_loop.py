"""Lockstep closed loop in one process: the companion's pure pipeline on the simulated plant.

No sockets and no clocks: each control tick the plant advances by its own fixed steps, the
companion sees the true state as its navigation estimate (estimation is tested apart), and
its PWM goes straight to the plant's actuators.  For controller evaluation and tuning.
"""
from __future__ import annotations

import collections
import math
from dataclasses import dataclass

import numpy as np

from companion.config.controller import Controller
from companion.config.mission import Mission
from companion.config.vehicle import Vehicle
from companion.estimation import (EARTH_RADIUS_M, AttitudeObservation, EstimatorParams, GpsObservation, NavEstimate,
                                  update)
from companion.frames import (EAST, HEADING, NORTH, ROLL, ROLL_RATE, SURGE, SWAY, YAW_RATE, body_to_ned, wrap_pi)
from companion.pipeline import Pipeline
from sitl.environment import EnvironmentConfig
from sitl.vessel import DEFAULT_DT_S, Vessel


DEFAULT_HOME = (35.0, 139.8)  # the SITL's default home; waypoints in lat/lon are taken about it


def truth_estimate(x, home=DEFAULT_HOME) -> NavEstimate:
    vn, ve = body_to_ned(x[SURGE], x[SWAY], x[HEADING])
    return NavEstimate(origin=home, x=(x[NORTH], x[EAST], vn, ve), roll_rad=x[ROLL], heading_rad=x[HEADING],
                       roll_rate_rad_s=x[ROLL_RATE], yaw_rate_rad_s=x[YAW_RATE], position_stamp_s=0.0,
                       attitude_stamp_s=0.0, gps_fix_type=3)


@dataclass(frozen=True)
class LinkImpairment:
    """A poor link between companion and autopilot, per control tick: telemetry and commands each
    delayed by ``delay_ticks`` and each lost with probability ``loss`` (a lost telemetry sample
    leaves the last one in use, a lost command the last applied), plus attitude sensor noise.
    Seeded: the same seed gives the same losses and noise."""
    delay_ticks: int = 0
    loss: float = 0.0
    heading_noise_deg: float = 0.0
    yaw_rate_noise_deg_s: float = 0.0
    seed: int = 0


@dataclass(frozen=True)
class SensorNoise:
    """What the autopilot tells the companion instead of the truth, as the SITL's sensors do
    (``SIM_GPS_NOISE``, ``SIM_GPS_VNOISE``, ``SIM_GPS_HZ``, ``SIM_ATT_NOISE``, ``SIM_GYR_NOISE``):
    GPS fixes at ``gps_hz`` through the companion's own estimator, noisy attitude every tick."""
    gps_noise_m: float = 0.3
    gps_velocity_noise_m_s: float = 0.05
    gps_hz: float = 5.0
    heading_noise_deg: float = 0.2
    yaw_rate_noise_deg_s: float = 0.3


class _Sensed:
    """The companion's view of the plant through noisy sensors and its estimator (seeded)."""

    def __init__(self, noise: SensorNoise, seed: int, params: EstimatorParams, home=DEFAULT_HOME):
        self.noise, self.home, self.params = noise, home, params
        self.rng = np.random.default_rng([seed, 11])
        self.est = NavEstimate(origin=home)
        self.next_fix_s = 0.0

    def estimate(self, x, t_s: float) -> NavEstimate:
        n = self.noise
        gps = []
        if t_s >= self.next_fix_s - 1e-9:
            self.next_fix_s += 1.0 / n.gps_hz
            vn, ve = body_to_ned(x[SURGE], x[SWAY], x[HEADING])
            vn += self.rng.normal(0.0, n.gps_velocity_noise_m_s)
            ve += self.rng.normal(0.0, n.gps_velocity_noise_m_s)
            north = x[NORTH] + self.rng.normal(0.0, n.gps_noise_m)
            east = x[EAST] + self.rng.normal(0.0, n.gps_noise_m)
            lat = self.home[0] + math.degrees(north / EARTH_RADIUS_M)
            lon = self.home[1] + math.degrees(east / (EARTH_RADIUS_M * math.cos(math.radians(self.home[0]))))
            gps.append(GpsObservation(t_s, lat, lon, math.hypot(vn, ve), math.degrees(math.atan2(ve, vn)) % 360.0,
                                      3, 0.8 + 0.2 * n.gps_noise_m))
        att = AttitudeObservation(t_s, x[ROLL], wrap_pi(x[HEADING] + self.rng.normal(0.0, math.radians(n.heading_noise_deg))),
                                  x[ROLL_RATE], x[YAW_RATE] + self.rng.normal(0.0, math.radians(n.yaw_rate_noise_deg_s)))
        self.est = update(self.est, t_s, gps, [att], self.params)
        return self.est


@dataclass
class Trace:
    t: np.ndarray
    state: np.ndarray          # (n, 8)
    pwm: np.ndarray            # (n, n_actuators)
    setpoints: list
    diagnostics: list


def run_closed_loop(plant: Vehicle, model_vehicle, controller: Controller, mission: Mission,
                    environment: EnvironmentConfig | None = None, seed: int = 0,
                    initial_state=None, plant_dt_s: float = DEFAULT_DT_S, link: LinkImpairment | None = None,
                    sensors: SensorNoise | None = None, pipeline: Pipeline | None = None) -> Trace:
    """``pipeline``: the companion's pipeline to drive (default: a new one from the three files;
    ``companion bench --pipeline`` passes one that records what it was given)."""
    vessel = Vessel(plant, environment, dt_s=plant_dt_s, seed=seed)
    vessel.reset(state=initial_state)
    pipe = pipeline if pipeline is not None else Pipeline(model_vehicle, controller, mission)
    dt = 1.0 / controller.rate_hz
    substeps = max(1, int(round(dt / vessel.dt_s)))
    total = sum(s.duration_s for s in mission.steps)
    link = link or LinkImpairment()
    rng = np.random.default_rng(link.seed)
    telemetry = collections.deque(maxlen=link.delay_ticks + 1)
    commands = collections.deque([pipe.neutral()] * (link.delay_ticks + 1), maxlen=link.delay_ticks + 1)
    seen, applied = None, pipe.neutral()
    sensed = _Sensed(sensors, seed, EstimatorParams.from_navigation(controller.navigation)) \
        if sensors is not None else None
    ts, xs, ps, sps, diags = [], [], [], [], []
    while vessel.time_s < total - 1e-9 and not pipe.progress.done:
        measured = list(vessel.state)
        if link.heading_noise_deg or link.yaw_rate_noise_deg_s:
            measured[HEADING] += rng.normal(0.0, math.radians(link.heading_noise_deg))
            measured[YAW_RATE] += rng.normal(0.0, math.radians(link.yaw_rate_noise_deg_s))
        telemetry.append(measured)
        if seen is None or rng.random() >= link.loss:
            seen = telemetry[0]
        nav = truth_estimate(seen) if sensed is None else sensed.estimate(seen, vessel.time_s)
        sp, pwm, diag = pipe.tick(nav, vessel.time_s, dt)
        commands.append(pwm)
        if rng.random() >= link.loss:
            applied = commands[0]
        for _ in range(substeps):
            vessel.step(applied)
        ts.append(vessel.time_s)
        xs.append(list(vessel.state))
        ps.append(list(applied))
        sps.append(sp)
        diags.append(diag)
    return Trace(np.array(ts), np.array(xs), np.array(ps), sps, diags)
