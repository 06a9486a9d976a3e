"""``sitl evaluate --campaign N``: robustness of the shipped controller files over random seas,
plant mismatch, sensor noise and loop delay, judged against issue 10's targets.

Each case is one task on one vehicle in lockstep (``sitl.closed_loop``: the companion's own
pipeline and estimator behind the SITL's sensor noise and a delayed link, on the simulated
plant).  Tasks, from the demo's rows:

  speed    0 -> cruise from rest, 60 s: overshoot <= 10 %, within 5 % in <= 30 s, steady <= 2 %
  heading  +30 deg at cruise (after 30 s at cruise, the mu_asv 60 s), 40 s: overshoot <= 10 %,
           within 2 deg in <= 20 s, steady <= 1 deg
  station  hold 120 s bow into the wind (starting so): after 60 s p95 <= 0.5 m and <= 3 deg,
           slow-drive PWM std <= 60 us
  roll     (the AUV) 10 deg/s roll rate at 1.5 m/s (after 30 s at it), 60 s: steady <= 10 %,
           surge steady <= 3 %

Speed and heading (the station's heading too, against the heading the companion holds, its
raw p95 recorded beside it) are judged on moving means over 3 s or 2 wave encounter periods (at
most 10 s), whichever is longer (first-order wave motion is not controllable); the station's
position raw; the steady values are means over the last 25 %.  Random draws per case (seeded by the case
number, so a case is the same whatever runs beside it): wind 0-12 m/s from any bearing with
gusts (std 10 % of the wind), Hs 0-0.5 m from the wind, current 0-0.5 m/s towards any bearing,
mass +-20 %, drag +-30 %, thrust +-15 % (the plant differs, the companion's file does not),
GPS noise x1-x2, at least 100 ms of loop delay (3 ticks each way at 50 Hz: 120 ms).  The AUV sees no wind and waves.

``--ideal sensors,delay,plant,waves,wind,current`` (``Ideal``): the same cases with some of that
taken away (no sensor noise, no link delay, the plant exactly its file, no waves, wind or
current), the rest drawn as before: what the failures owe to what the companion cannot know
against what the sea and the actuators leave (seed 1, mu_asv: 123 of 200 as drawn, 145 with
sensors, delay and plant ideal, 149 with no waves).  Records and summary name what was taken away.
"""
from __future__ import annotations

import json
import math
import os
import sys
import time
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import numpy as np

from companion.config.controller import load_controller
from companion.config.mission import parse_mission
from companion.config.vehicle import Vehicle, load_vehicle
from companion.frames import GRAVITY_M_S2
from companion.metrics import hold_metrics, step_metrics
from companion.names import NamedEnum
from companion.thruster_data import PWM_MAX_US, PWM_MIN_US, T200_MAX_FORWARD_N, T200_MAX_VOLTAGE_V
from sitl.closed_loop import LinkImpairment, SensorNoise, run_closed_loop
from sitl.environment import EnvironmentConfig

WAVE_MEAN_S = 3.0
SMALL_RUN_CASES = 8          # fewer, by default: this process (sitl evaluate --campaign --bench: cluster_start_s)
STATION_S, STATION_SETTLE_S = 120.0, 60.0   # as the demo: the 13.6 s drive needs a minute to settle a hold


@dataclass(frozen=True)
class VehicleSpec:
    controller: str
    cruise_m_s: float
    tasks: tuple[str, ...]
    sea: bool = True             # surface vehicle: wind and waves apply
    lead_s: float = 30.0         # at cruise before a step made under way (heading, roll): the drive settles


VEHICLES = {
    "mu_asv": VehicleSpec("mu_asv_station", 1.0, ("station", "speed", "heading"), lead_s=60.0),  # 13.6 s drive
    "touristant": VehicleSpec("touristant_surge_heading", 2.0, ("speed", "heading")),
    "otter": VehicleSpec("otter_surge_heading", 1.0, ("speed", "heading")),
    "auv_2dof": VehicleSpec("auv_surge_roll_robust", 1.5, ("speed", "roll"), sea=False),
}


@dataclass(frozen=True)
class Case:
    vehicle: str
    task: str
    index: int
    wind_m_s: float
    wind_from_deg: float
    wave_hs_m: float
    current_m_s: float
    current_to_deg: float
    mass_scale: float
    drag_scale: float
    thrust_scale: float
    gps_noise_scale: float
    delay_ticks_each_way: int
    attitude_noise_scale: float = 1.0    # the SITL's attitude noise (SensorNoise's defaults) times this


class Ideal(NamedEnum):
    """What ``sitl evaluate --campaign --ideal`` takes out of each drawn case."""
    SENSORS = "sensors"    # no GPS or attitude noise
    DELAY = "delay"        # no link delay
    PLANT = "plant"        # the plant is the companion's file (no mass, drag or thrust mismatch)
    WAVES = "waves"
    WIND = "wind"
    CURRENT = "current"


# per part, the case's fields it sets
TAKEN_OUT = {Ideal.SENSORS: {"gps_noise_scale": 0.0, "attitude_noise_scale": 0.0},
             Ideal.DELAY: {"delay_ticks_each_way": 0},
             Ideal.PLANT: {"mass_scale": 1.0, "drag_scale": 1.0, "thrust_scale": 1.0},
             Ideal.WAVES: {"wave_hs_m": 0.0}, Ideal.WIND: {"wind_m_s": 0.0}, Ideal.CURRENT: {"current_m_s": 0.0}}


def parse_ideal(text: str) -> frozenset[Ideal]:
    """``--ideal``'s comma-separated parts; ValueError naming the allowed ones."""
    parts = [p.strip() for p in text.split(",") if p.strip()]
    allowed = [i.value for i in Ideal]
    unknown = [p for p in parts if p not in allowed]
    if unknown or not parts:
        raise ValueError(f"--ideal {text!r}: {'unknown ' + ', '.join(unknown) if unknown else 'nothing given'} "
                         f"(allowed: {', '.join(allowed)}, comma-separated)")
    return frozenset(Ideal(p) for p in parts)


def ideal_names(ideal: frozenset[Ideal]) -> list[str]:
    """What the records, the store's header and the table say was taken out (sorted, strings)."""
    return sorted(map(str, ideal))


def idealised(case: Case, ideal: frozenset[Ideal]) -> Case:
    """The drawn case with ``ideal``'s parts taken away (the other draws kept as they were)."""
    return replace(case, **{k: v for part in ideal for k, v in TAKEN_OUT[part].items()})


def draw_cases(vehicle: str, n: int, seed: int = 0, delay_s: float = 0.1,
               ideal: frozenset[Ideal] = frozenset()) -> list[Case]:
    spec = VEHICLES[vehicle]
    out = []
    for i in range(n):
        rng = np.random.default_rng([seed, i, sum(map(ord, vehicle))])
        task = spec.tasks[i % len(spec.tasks)]
        wind = float(rng.uniform(0.0, 12.0)) if spec.sea else 0.0
        hs = float(rng.uniform(0.0, 0.5)) if spec.sea else 0.0
        rate = load_controller(spec.controller).rate_hz
        out.append(Case(vehicle, task, i, wind, float(rng.uniform(0.0, 360.0)), hs, float(rng.uniform(0.0, 0.5)),
                        float(rng.uniform(0.0, 360.0)), float(rng.uniform(0.8, 1.2)), float(rng.uniform(0.7, 1.3)),
                        float(rng.uniform(0.85, 1.15)), float(rng.uniform(1.0, 2.0)),
                        math.ceil(delay_s / 2.0 * rate - 1e-9)))   # at least delay_s in all
    return [idealised(c, ideal) for c in out] if ideal else out


def _scaled_voltage(voltage_v: float, scale: float) -> float:
    """The battery voltage at which a T200 gives ``scale`` times its thrust at ``voltage_v``."""
    fwd = float(np.interp(voltage_v, T200_MAX_VOLTAGE_V, T200_MAX_FORWARD_N)) * scale
    return float(np.interp(fwd, T200_MAX_FORWARD_N, T200_MAX_VOLTAGE_V))


def mismatched_plant(v: Vehicle, mass_scale: float, drag_scale: float, thrust_scale: float) -> Vehicle:
    """The plant the case runs: heavier or lighter, more or less drag, stronger or weaker actuators."""
    rb = replace(v.rigid_body, mass_kg=v.rigid_body.mass_kg * mass_scale,
                 yaw_inertia_kg_m2=v.rigid_body.yaw_inertia_kg_m2 * mass_scale,
                 roll_inertia_kg_m2=v.rigid_body.roll_inertia_kg_m2 * mass_scale)
    damping = replace(v.damping, **{k: getattr(v.damping, k) * drag_scale for k in v.damping.__dataclass_fields__
                                    if k != "source" and isinstance(getattr(v.damping, k), float)})
    acts = tuple(replace(a, max_forward_n=a.max_forward_n * thrust_scale, max_reverse_n=a.max_reverse_n * thrust_scale,
                         area_m2=a.area_m2 * thrust_scale, max_moment_n_m=a.max_moment_n_m * thrust_scale)
                 for a in v.actuators)
    battery = v.battery
    if any(a.kind == "thruster" and a.curve == "t200" for a in v.actuators):
        battery = replace(battery, voltage_v=_scaled_voltage(battery.voltage_v, thrust_scale))
    return replace(v, rigid_body=rb, damping=damping, actuators=acts, battery=battery)


def _mission(case: Case, spec: VehicleSpec):
    """(mission, initial state, seconds before the judged window) for the case's task."""
    zero = [0.0] * 8
    if case.task == "speed":
        steps = [{"name": "speed", "duration_s": 60, "surge_m_s": spec.cruise_m_s, "heading_deg": 0}]
        if case.vehicle == "auv_2dof":
            steps = [{"name": "speed", "duration_s": 60, "surge_m_s": spec.cruise_m_s, "roll_rate_deg_s": 0}]
        return steps, zero
    # a step under way starts from a boat at cruise: started at cruise speed with the drive at rest,
    # the hull would slow down in the first seconds and the step would be judged on a speed
    # recovery (the mu_asv's 13.6 s drive: down to 0.03 m/s into 10 m/s wind, then a turn at no way)
    x0 = list(zero)
    x0[4] = spec.cruise_m_s
    if case.task == "heading":
        lead = {"name": "cruise", "duration_s": spec.lead_s, "surge_m_s": spec.cruise_m_s, "heading_deg": 0}
        return [lead, {"name": "heading", "duration_s": 40, "surge_m_s": spec.cruise_m_s, "heading_deg": 30}], x0
    if case.task == "roll":
        lead = {"name": "cruise", "duration_s": spec.lead_s, "surge_m_s": spec.cruise_m_s, "roll_rate_deg_s": 0}
        return [lead, {"name": "roll", "duration_s": 60, "surge_m_s": spec.cruise_m_s, "roll_rate_deg_s": 10}], x0
    x0 = list(zero)
    x0[2] = math.radians(case.wind_from_deg)      # already bow into the wind: the hold, not the turn, is judged
    return [{"name": "station", "duration_s": STATION_S, "hold": "here", "heading_deg": case.wind_from_deg}], x0


MEAN_WINDOW_MAX_S = 10.0


def mean_window_s(sea: EnvironmentConfig, heading_deg: float = 0.0, speed_m_s: float = 0.0) -> float:
    """The judging window: 3 s (the demo's, 1.4 peak periods at Hs 0.2 m) or two periods of the
    case's waves as the boat meets them, whichever is longer, at most 10 s.  Whole periods: a
    moving mean over 1.5 periods keeps |sin(1.5 pi) / (1.5 pi)| = 21 % of a wave's swing (at Hs
    0.4 m the mu_asv's surge swings +-0.25 m/s: a 5 % band on 1 m/s judged the waves), over two
    periods none of the peak's.  A boat under way
    meets the waves at the encounter frequency omega_e = omega_p - omega_p^2 U cos(chi) / g
    (chi between its heading and the waves' travel): running before them it meets them seldom
    (at 2 m/s before Tp 3.2 s waves, every 5 s), and the surge and yaw they cause swing at that
    period, so a window of the waves' own period would judge the wave motion, not the control."""
    if sea.wave_hs_m <= 0.0:
        return WAVE_MEAN_S
    omega_p = 2.0 * math.pi / sea.peak_period_s
    wave_from = sea.wave_from_deg if sea.wave_from_deg is not None else sea.wind_from_deg
    chi = math.radians(heading_deg - (wave_from + 180.0))
    omega_e = abs(omega_p - omega_p ** 2 * speed_m_s * math.cos(chi) / GRAVITY_M_S2)
    period_s = 2.0 * math.pi / omega_e if omega_e > 0.0 else math.inf
    return min(MEAN_WINDOW_MAX_S, max(WAVE_MEAN_S, 2.0 * period_s))


def moving_mean(y: np.ndarray, n: int) -> np.ndarray:
    c = np.concatenate(([0.0], np.cumsum(y)))
    i = np.arange(len(y))
    lo, hi = np.maximum(0, i - n // 2), np.minimum(len(y), i + n // 2 + 1)
    return (c[hi] - c[lo]) / (hi - lo)


def run_case(case: Case) -> dict:
    spec = VEHICLES[case.vehicle]
    model = load_vehicle(case.vehicle)
    plant = mismatched_plant(model, case.mass_scale, case.drag_scale, case.thrust_scale)
    cfg = load_controller(spec.controller)
    steps, x0 = _mission(case, spec)
    mission = parse_mission({"name": case.task, "steps": steps}, "campaign")
    sea = EnvironmentConfig(wind_speed_m_s=case.wind_m_s, wind_from_deg=case.wind_from_deg,
                            gust_std_m_s=0.1 * case.wind_m_s, wave_hs_m=case.wave_hs_m,
                            current_speed_m_s=case.current_m_s, current_to_deg=case.current_to_deg)
    base = SensorNoise()
    sensors = replace(base, gps_noise_m=base.gps_noise_m * case.gps_noise_scale,
                      gps_velocity_noise_m_s=base.gps_velocity_noise_m_s * case.gps_noise_scale,
                      heading_noise_deg=base.heading_noise_deg * case.attitude_noise_scale,
                      yaw_rate_noise_deg_s=base.yaw_rate_noise_deg_s * case.attitude_noise_scale)
    link = LinkImpairment(delay_ticks=case.delay_ticks_each_way, seed=case.index)
    rec = {"case": asdict(case)}
    try:
        tr = run_closed_loop(plant, model, cfg, mission, sea, seed=case.index, initial_state=x0, sensors=sensors,
                             link=link)
    except (FloatingPointError, ValueError, OverflowError) as exc:    # a diverging case is a result
        return {**rec, "passed": False, "diverged": str(exc)}
    if not np.all(np.isfinite(tr.state)):
        return {**rec, "passed": False, "diverged": "the state is not finite"}
    final = steps[-1]
    speed = 0.0 if case.task == "station" else spec.cruise_m_s     # holding station the boat meets the waves at rest
    n = max(1, int(round(mean_window_s(sea, float(final.get("heading_deg") or 0.0), speed) * cfg.rate_hz)))
    metrics, checks = _judge(case, spec, judged_step(tr, len(steps) - 1), n, model)
    return {**rec, "metrics": metrics, "checks": checks, "passed": all(checks.values())}


def judged_step(tr, index: int):
    """The part of the trace where the mission ran step ``index`` (the lead-in is not judged)."""
    keep = np.array([sp.step_index == index for sp in tr.setpoints])
    return replace(tr, t=tr.t[keep], state=tr.state[keep], pwm=tr.pwm[keep],
                   setpoints=[sp for sp, k in zip(tr.setpoints, keep) if k],
                   diagnostics=[d for d, k in zip(tr.diagnostics, keep) if k])


def _slow_thrusters(model: Vehicle) -> list[int]:
    return [i for i, a in enumerate(model.actuators) if a.kind == "thruster" and a.lag_s > 1.0]


def chatter(pwm_us: np.ndarray, model: Vehicle) -> dict:
    """Issue 10's chatter figures over a stretch of PWM (ticks x actuators): the largest standard
    deviation of a thruster's PWM (and of a slow drive's, the mu_asv's mains, where there is one),
    and the largest mean |PWM change| per tick of any actuator.  Recorded, not judged, for the
    steps: the targets bound the slow drive's std only holding station."""
    thrusters = [i for i, a in enumerate(model.actuators) if a.kind == "thruster"]
    out = {"thruster_pwm_std_us": float(np.max(np.std(pwm_us[:, thrusters], axis=0))) if thrusters else 0.0,
           "pwm_change_us_tick": float(np.max(np.mean(np.abs(np.diff(pwm_us, axis=0)), axis=0)))
           if len(pwm_us) > 1 else 0.0}
    slow = _slow_thrusters(model)
    if slow:
        out["slow_pwm_std_us"] = float(np.max(np.std(pwm_us[:, slow], axis=0)))
    return out


SATURATED_SHARE = 0.05   # a failed case "at the limit": an actuator at its end stop this share of the holding part


def saturated_share(pwm_us: np.ndarray) -> float:
    """The share of ticks with some actuator at its PWM end stop (1100 / 1900 us), taken where the
    boat should hold (a step's last quarter, the hold's judged minute; not a speed step's full-
    throttle start): a case that fails there with its actuators at the stops lacked the authority
    (the record says so, as issue 10 asks, rather than the band being widened)."""
    at_stop = (pwm_us <= PWM_MIN_US + 0.5) | (pwm_us >= PWM_MAX_US - 0.5)
    return float(np.mean(np.any(at_stop, axis=1))) if len(pwm_us) else 0.0


def _judge(case: Case, spec: VehicleSpec, tr, n: int, model: Vehicle) -> tuple[dict, dict]:
    met, checks = _judge_task(case, spec, tr, n, model)
    t = tr.t - tr.t[0]
    holding = t >= (STATION_SETTLE_S if case.task == "station" else 0.75 * t[-1])
    return {**met, "saturated_share": saturated_share(tr.pwm[holding])}, checks


def _judge_task(case: Case, spec: VehicleSpec, tr, n: int, model: Vehicle) -> tuple[dict, dict]:
    t = tr.t - tr.t[0]
    steady = t >= 0.75 * t[-1]   # where the steady values are taken
    if case.task == "speed":
        m = step_metrics(t, moving_mean(tr.state[:, 4], n), 0.0, spec.cruise_m_s, band_pct=5.0)
        met = {"overshoot_pct": m.overshoot_pct, "settling_s": m.settling_time_s, "steady_pct": m.steady_error_pct,
               **chatter(tr.pwm[steady], model)}
        return met, {"overshoot": m.overshoot_pct <= 10.0, "settling": m.settling_time_s <= 30.0,
                     "steady": m.steady_error_pct <= 2.0}
    if case.task == "heading":
        h = moving_mean(np.degrees(np.unwrap(tr.state[:, 2])), n)
        m = step_metrics(t, h, 0.0, 30.0, band_abs=2.0)
        steady_deg = m.steady_error_pct * 30.0 / 100.0
        met = {"overshoot_pct": m.overshoot_pct, "settling_s": m.settling_time_s, "steady_deg": steady_deg,
               **chatter(tr.pwm[steady], model)}
        return met, {"overshoot": m.overshoot_pct <= 10.0, "settling": m.settling_time_s <= 20.0,
                     "steady": steady_deg <= 1.0}
    if case.task == "roll":
        p = float(np.degrees(np.mean(tr.state[steady, 7])))
        u = float(np.mean(tr.state[steady, 4]))
        met = {"roll_rate_deg_s": p, "surge_m_s": u}
        return met, {"roll_rate": abs(p / 10.0 - 1.0) <= 0.10, "surge": abs(u / spec.cruise_m_s - 1.0) <= 0.03}
    keep = t >= STATION_SETTLE_S
    sp = tr.setpoints[0]
    x = tr.state[keep]
    # against the heading the companion holds: the step's, or its weathervane heading
    held = np.array([d.get("weather_heading", math.radians(case.wind_from_deg)) for d in tr.diagnostics])
    herr = (tr.state[:, 2] - held + math.pi) % (2 * math.pi) - math.pi
    # the heading as the speed and heading tasks judge it: its moving mean over two wave periods.
    # Off the waves (a weathervane turned towards a current) a 2 m board yaws several degrees at
    # the wave frequency, which no thruster loop should chase (DP systems filter it out: Fossen,
    # Handbook of Marine Craft Hydrodynamics and Motion Control, 2011, ch. 11.3); the raw p95 is
    # recorded beside it.  The position is judged raw: its errors are slow drift, not wave motion
    hm = hold_metrics(x[:, 0] - sp.hold_north_m, x[:, 1] - sp.hold_east_m, moving_mean(herr, n)[keep])
    raw_deg = float(np.percentile(np.degrees(np.abs(herr[keep])), 95))
    slow = _slow_thrusters(model)
    std = float(np.max(np.std(tr.pwm[keep][:, slow], axis=0))) if slow else 0.0
    met = {"p95_m": hm["p95_distance_m"], "p95_deg": hm["p95_heading_err_deg"], "p95_deg_raw": raw_deg,
           "slow_pwm_std_us": std}
    return met, {"position": hm["p95_distance_m"] <= 0.5, "heading": hm["p95_heading_err_deg"] <= 3.0,
                 "pwm_std": std <= 60.0}


def inputs_digest(vehicles: list[str]) -> str:
    """SHA-256 (16 hex digits) of the vehicle and controller files the cases load: a results
    store written before one of them changed is another run's, not one to resume."""
    import hashlib

    from companion.config.controller import CONTROLLER_DIR
    from companion.config.schema import resolve_param_file
    from companion.config.vehicle import vehicle_path
    h = hashlib.sha256()
    for v in vehicles:
        for p in (vehicle_path(v), resolve_param_file(VEHICLES[v].controller, CONTROLLER_DIR)):
            h.update(Path(p).read_bytes())
    return h.hexdigest()[:16]


@dataclass
class CampaignStats:
    """How a run went: chunks run now, chunks and cases taken from the results store."""
    chunks_run: int = 0
    cases_run: int = 0
    chunks_resumed: int = 0
    cases_resumed: int = 0
    engine: str = ""


def run_campaign(vehicles: list[str], n: int, seed: int = 0, workers: int | None = None, cluster: str | None = None,
                 chunk: int | None = None, store: Path | None = None, progress: bool = False,
                 stats: CampaignStats | None = None, ideal: frozenset[Ideal] = frozenset()) -> list[dict]:
    """The records of every case, in case order (vehicle, then case number), whatever runs them:
    chunks of ``chunk`` cases on ``sitl.engine``'s engine (this process, a local Dask cluster of
    ``workers``, or the cluster at ``cluster``).  With ``store`` (a JSON-lines file), finished
    chunks are appended as they come and a rerun skips the cases already there.  ``ideal``: what
    is taken out of every case (``idealised``)."""
    from sitl.batch_eval import auto_chunk_size, campaign_chunks
    from sitl.engine import ChunkLost, cluster_address, open_engine, run_chunks
    from sitl.results_store import ResultsStore
    stats = stats if stats is not None else CampaignStats()
    cases = [c for v in vehicles for c in draw_cases(v, n, seed, ideal=ideal)]
    db = None
    if store is not None:
        db = ResultsStore(store, {"store": "sitl campaign", "vehicles": list(vehicles), "n": n, "seed": seed,
                                  "inputs": inputs_digest(vehicles),
                                  # only when given: a store of the drawn cases written before --ideal resumes
                                  **({"ideal": ideal_names(ideal)} if ideal else {})})
        stats.chunks_resumed = db.chunks_read
    todo = [c for c in cases if db is None or (c.vehicle, c.index) not in db.records]
    stats.cases_resumed = len(cases) - len(todo)
    w = workers or os.cpu_count() or 1
    if workers is None and not cluster_address(cluster) and len(todo) < SMALL_RUN_CASES:
        w = 1       # a local cluster's 1-1.5 s start-up is more than a few cases take in this process
    chunks = campaign_chunks(todo, chunk or auto_chunk_size(len(todo), w))
    got: dict[tuple, dict] = dict(db.records) if db is not None else {}

    def collect(i, records):
        keys = chunks[i].keys()
        if isinstance(records, ChunkLost):      # e.g. it killed its workers: each case fails, the run goes on
            records = [json.loads(json.dumps({"case": asdict(c), "passed": False, "diverged": records.reason}))
                       for c in chunks[i].cases_]
        if db is not None:
            db.append(keys, records)
        got.update(zip(map(tuple, keys), records))

    with open_engine(cluster, workers=w, chunks=len(chunks)) as engine:
        stats.engine = engine.description
        run_chunks(engine, chunks, collect, progress=progress, done_cases=stats.cases_resumed,
                   total_cases=len(cases), desc="sitl campaign")
    stats.chunks_run, stats.cases_run = len(chunks), len(todo)
    return [got[(c.vehicle, c.index)] for c in cases]


def summary(records: list[dict]) -> dict:
    out: dict = {}
    for r in records:
        c = r["case"]
        s = out.setdefault(c["vehicle"], {"cases": 0, "passed": 0, "by_task": {}})
        s["cases"] += 1
        s["passed"] += r["passed"]
        t = s["by_task"].setdefault(c["task"], {"cases": 0, "passed": 0, "failed_checks": {}, "failed_saturated": 0})
        t["cases"] += 1
        t["passed"] += r["passed"]
        for k, ok in r.get("checks", {"diverged": False}).items():
            if not ok:
                t["failed_checks"][k] = t["failed_checks"].get(k, 0) + 1
        met = r.get("metrics", {})
        if not r["passed"] and met.get("saturated_share", 0.0) >= SATURATED_SHARE:
            t["failed_saturated"] += 1
        std = met.get("slow_pwm_std_us", met.get("thruster_pwm_std_us"))   # a slow drive's, where there is one
        if std is not None:
            t.setdefault("_pwm_std", []).append(std)
    for s in out.values():
        s["pass_rate"] = s["passed"] / s["cases"]
        for t in s["by_task"].values():   # chatter: the median case's PWM std at steady state
            stds = t.pop("_pwm_std", [])
            t["median_pwm_std_us"] = float(np.median(stds)) if stds else None
    return out


def text_summary(summ: dict, wall_s: float, ideal: frozenset[Ideal] = frozenset()) -> str:
    lines = [f"ideal: {', '.join(ideal_names(ideal))} taken out of every case (--ideal): not the campaign's "
             "figures"] if ideal else []
    lines += [f"{'vehicle':<12}{'task':<9}{'cases':>6}{'passed':>8}{'rate':>7}{'PWM std':>9}  failed checks"]
    for v, s in summ.items():
        for task, t in s["by_task"].items():
            fails = ", ".join(f"{k} {n}" for k, n in sorted(t["failed_checks"].items())) or "-"
            if t["failed_saturated"]:
                fails += f" ({t['failed_saturated']} of the failed at an actuator's end stop)"
            std = t.get("median_pwm_std_us")
            std_text = f"{std:>6.0f} us" if std is not None else f"{'-':>9}"
            lines.append(f"{v:<12}{task:<9}{t['cases']:>6}{t['passed']:>8}{100 * t['passed'] / t['cases']:>6.0f}%"
                         f"{std_text}  {fails}")
        lines.append(f"{v:<12}{'all':<9}{s['cases']:>6}{s['passed']:>8}{100 * s['pass_rate']:>6.0f}%"
                     f"  {'meets' if s['pass_rate'] >= 0.95 else 'BELOW'} the 95 % goal")
    lines.append(f"wall time {wall_s:.0f} s")
    return "\n".join(lines)


def plot_pass_rate(records: list[dict], path: Path) -> Path:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    edges = np.arange(0.0, 12.01, 2.0)
    fig, ax = plt.subplots(figsize=(7, 4))
    for v in sorted({r["case"]["vehicle"] for r in records}):
        rs = [r for r in records if r["case"]["vehicle"] == v]
        w = np.array([r["case"]["wind_m_s"] for r in rs])
        ok = np.array([r["passed"] for r in rs], float)
        idx = np.clip(np.digitize(w, edges) - 1, 0, len(edges) - 2)
        rate = [ok[idx == i].mean() * 100 if np.any(idx == i) else np.nan for i in range(len(edges) - 1)]
        ax.plot(0.5 * (edges[:-1] + edges[1:]), rate, "o-", label=v)
    ax.axhline(95.0, color="k", ls=":", lw=0.8)
    ax.set_xlabel("wind speed (m/s)")
    ax.set_ylabel("cases passed (%)")
    ax.set_ylim(0, 105)
    ax.legend(fontsize=8)
    ax.set_title("robustness campaign: pass rate against wind speed")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def cmd_campaign(n: int, vehicles: list[str], as_json: bool, out_dir: str | None, seed: int = 0,
                 workers: int | None = None, cluster: str | None = None, chunk: int | None = None,
                 bench: bool = False, ideal: frozenset[Ideal] = frozenset()) -> int:
    from sitl.results_store import StoreMismatch
    if bench:
        return _cmd_bench(n, vehicles, seed, workers or 2, cluster, chunk, as_json)
    t0 = time.monotonic()
    stats = CampaignStats()
    store = Path(out_dir) / "results.jsonl" if out_dir else None
    try:
        records = run_campaign(vehicles, n, seed, workers, cluster, chunk, store, progress=sys.stderr.isatty(),
                               stats=stats, ideal=ideal)
    except StoreMismatch as exc:
        print(f"sitl evaluate: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("sitl evaluate: interrupted" + (f"; the finished chunks are in {store}: rerun with the same --out to "
                                              "resume" if store else ""), file=sys.stderr)
        return 130
    except OSError as exc:          # e.g. no scheduler at --cluster
        print(f"sitl evaluate: {exc} (is the cluster at {cluster or os.environ.get('DASK_SCHEDULER_ADDRESS')} "
              f"running? start it with `dask scheduler`)", file=sys.stderr)
        return 2
    wall = time.monotonic() - t0
    if stats.cases_resumed:
        print(f"resumed {stats.cases_resumed} cases ({stats.chunks_resumed} chunks) from {store}; "
              f"ran {stats.cases_run} on {stats.engine}", file=sys.stderr)
    summ = summary(records)
    strict = json.loads(json.dumps(records, default=float).replace("Infinity", "null").replace("NaN", "null"))
    head = {"ideal": ideal_names(ideal)}
    if as_json:
        print(json.dumps({**head, "summary": summ, "wall_s": round(wall, 1), "records": strict}, indent=1))
    else:
        print(text_summary(summ, wall, ideal))
    if out_dir:
        d = Path(out_dir)
        d.mkdir(parents=True, exist_ok=True)
        (d / "campaign.json").write_text(json.dumps({**head, "summary": summ, "wall_s": wall, "records": strict},
                                                    indent=1))
        p = plot_pass_rate(records, d / "pass_rate.png")
        if not as_json:
            print(f"wrote {d / 'campaign.json'}, {p}")
    return 0


def _cmd_bench(n: int, vehicles: list[str], seed: int, workers: int, cluster: str | None, chunk: int | None,
               as_json: bool) -> int:
    """The campaign's cases in this process, then on ``workers`` Dask workers: cases/s and ratio."""
    from sitl.batch_eval import auto_chunk_size, campaign_chunks
    from sitl.engine import bench_chunks, cluster_address
    cases = [c for v in vehicles for c in draw_cases(v, n, seed)]
    rec = bench_chunks(campaign_chunks(cases, chunk or auto_chunk_size(len(cases), workers)), workers,
                       address=cluster_address(cluster))
    print(json.dumps(rec) if as_json else "\n".join(f"{k}: {v}" for k, v in rec.items()))
    return 0
