"""``sitl evaluate``: the seed papers' closed-loop results, reproduced in process (lockstep, no sockets).

Scenarios
  seed001_table2  touristant on its virtual inputs (X_prop, delta_1, delta_2), seed 001 eqs.
                  (30)-(34), eta = phi = 1, set-points 4.6 m/s surge, 1 m/s sway, 1 rad/s yaw
                  together, 40 s, in three sea states.  Variant "paper": the controller knows
                  the wind and wave forces (sampled at each 50 Hz tick, held over it, as a real
                  force sensor would be); "realistic": it does not; "robust": it does not either,
                  and estimates them (the dob law: a disturbance observer beside the same
                  model, eta = phi = 1 still), judged against issue 10's targets.
  seed000         auv_2dof through the companion's pipeline (params/controllers/auv_surge_roll):
                  surge 1.5 m/s while a roll rate of 10 deg/s is held, 60 s.
  seed002_dps     mu_asv station keeping with seed 002's simple DPS, GA1 and GA2 (and the
                  tuned set, if params/controllers/mu_asv_tuned.yaml exists), on the
                  ``sitl tune`` scenario.
"""
from __future__ import annotations

import json
import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from companion.config.controller import load_controller
from companion.config.mission import parse_mission
from companion.config.vehicle import load_vehicle
from companion.control.seed001 import ObserverState, seed001_control, seed001_robust
from companion.frames import wrap_pi
from companion.metrics import sliding_condition, step_metrics
from companion.vehicle_model import PhysicalModel
from sitl.environment import EnvironmentConfig
from sitl.vessel import Vessel

DEFINITIONS = {
    "steady_error_pct": "|mean of the response over the last 25 % of the run - set-point| / |set-point| x 100",
    "tracking_rms_pct": "RMS of (response - set-point) over the same window / |set-point| x 100 (wave motion)",
    "settling_time_s": "from the start until the response stays within 2 % of the set-point to the end (inf: never)",
    "overshoot_pct": "largest excursion beyond the set-point in the step's direction / |set-point| x 100",
    "sliding_condition_share": "share of the time outside the boundary layer (|S| > phi) where S dS/dt <= -eta |S| "
                               "held (numerical dS/dt, 2 % of eta allowed)",
    "reaching_time_s": "first time |S| <= phi; reaching_bound_s = |S(0)| / eta, the condition's bound to S = 0",
    "seed002_dps": "RMS over the 60 s run, p95 over its last 30 s; chatter = mean |PWM change| per tick over the "
                   "thrusters; eqs. (16)-(17) have no eta, so their check is S dS/dt <= 0 outside |S| > alpha",
}

CONDITIONS = {
    "no environment": EnvironmentConfig(),
    "wind 15 m/s, waves 0.4 m": EnvironmentConfig(wind_speed_m_s=15.0, wave_hs_m=0.4),
    "wind 23 m/s, waves 0.6 m": EnvironmentConfig(wind_speed_m_s=23.0, wave_hs_m=0.6),
}
# seed 001 Table 2 (steady error %, settling time s); overshoot 0 % everywhere
PAPER_TABLE2 = {
    ("no environment", "surge"): (0.12, 8.5), ("no environment", "sway"): (0.14, 6.4),
    ("no environment", "yaw"): (0.15, 6.5),
    ("wind 15 m/s, waves 0.4 m", "surge"): (0.15, 10.1), ("wind 15 m/s, waves 0.4 m", "sway"): (0.17, 8.0),
    ("wind 15 m/s, waves 0.4 m", "yaw"): (0.18, 7.2),
    ("wind 23 m/s, waves 0.6 m", "surge"): (0.17, 11.0), ("wind 23 m/s, waves 0.6 m", "sway"): (0.2, 9.4),
    ("wind 23 m/s, waves 0.6 m", "yaw"): (0.2, 8.1),
}
SEED001_SETPOINTS = {"surge": 4.6, "sway": 1.0, "yaw": 1.0}   # m/s, m/s, rad/s
SEED001_STATE_INDEX = {"surge": 4, "sway": 5, "yaw": 6}
# The robust variant's observer: the virtual inputs act at once and the state is measured
# without noise, so it can follow the wave force (40 rad/s, at 50 Hz; 10 rad/s leaves 1.6 % RMS)
ROBUST_OBSERVER_RAD_S = 40.0
VARIANTS = ("paper", "realistic", "robust")
# issue 10's targets for the robust variant, per condition: steady %, overshoot %, settling s
ROBUST_TARGETS = {"no environment": (0.5, 2.0, 15.0), "wind 15 m/s, waves 0.4 m": (0.5, 2.0, 15.0),
                  "wind 23 m/s, waves 0.6 m": (1.0, 5.0, 20.0)}


@dataclass
class Run:
    """One closed-loop run: time, the responses per motion, the sliding variables per motion."""
    t: np.ndarray
    response: dict[str, np.ndarray]
    setpoint: dict[str, float]
    s: dict[str, np.ndarray]
    eta: dict[str, float]
    phi: dict[str, float]
    track: np.ndarray | None = None   # (ticks, 2) north, east
    saturation_share: float | None = None   # of the ticks where a virtual input hit its limit


def run_seed001(variant: str, environment: EnvironmentConfig, seed: int = 1, duration_s: float = 40.0,
                rate_hz: float = 50.0, eta: float = 1.0, phi: float = 1.0) -> Run:
    vehicle = load_vehicle("touristant")
    model = PhysicalModel.from_vehicle(vehicle)
    vessel = Vessel(vehicle, environment, seed=seed)
    substeps = max(1, int(round(1.0 / rate_hz / vessel.dt_s)))
    ticks = int(round(duration_s * rate_hz))
    t, xs, ss = np.empty(ticks), np.empty((ticks, 3)), np.empty((ticks, 3))
    sp = SEED001_SETPOINTS
    vi = vehicle.virtual_inputs
    obs, saturated = ObserverState(), 0
    for k in range(ticks):
        x = vessel.state
        if variant == "robust":
            c, obs = seed001_robust(model, x[4], x[5], x[6], sp["surge"], sp["sway"], sp["yaw"], eta, phi, obs,
                                    1.0 / rate_hz, ROBUST_OBSERVER_RAD_S)
        else:
            known = vessel.environment_forces() if variant == "paper" else (0.0, 0.0, 0.0)
            c = seed001_control(model, x[4], x[5], x[6], sp["surge"], sp["sway"], sp["yaw"], eta, phi, known)
        t[k] = vessel.time_s
        ss[k] = (c.surge.s, c.sway.s, c.yaw.s)
        saturated += (abs(c.x_prop_n) > vi.max_thrust_n or abs(c.delta1_rad) > vi.max_delta_rad
                      or abs(c.delta2_rad) > vi.max_delta_rad)
        for _ in range(substeps):
            vessel.step_virtual(c.x_prop_n, c.delta1_rad, c.delta2_rad)
        xs[k] = [vessel.state[SEED001_STATE_INDEX[m]] for m in sp]
    motions = list(sp)
    return Run(t, {m: xs[:, i] for i, m in enumerate(motions)}, dict(sp), {m: ss[:, i] for i, m in enumerate(motions)},
               {m: eta for m in motions}, {m: phi for m in motions}, saturation_share=saturated / ticks)


def run_seed000(duration_s: float = 60.0, surge_m_s: float = 1.5, roll_rate_deg_s: float = 10.0) -> Run:
    from sitl.closed_loop import run_closed_loop
    vehicle = load_vehicle("auv_2dof")
    cfg = load_controller("auv_surge_roll")
    mission = parse_mission({"name": "seed 000", "steps": [{"duration_s": duration_s, "surge_m_s": surge_m_s,
                                                             "roll_rate_deg_s": roll_rate_deg_s}]}, "sitl evaluate")
    tr = run_closed_loop(vehicle, vehicle, cfg, mission)
    t = tr.t - tr.t[0]
    s = {"surge": np.array([d.get("surge_s", np.nan) for d in tr.diagnostics]),
         "roll_rate": np.array([d.get("roll_rate_s", np.nan) for d in tr.diagnostics])}
    return Run(t, {"surge": tr.state[:, 4], "roll_rate": tr.state[:, 7]},
               {"surge": surge_m_s, "roll_rate": math.radians(roll_rate_deg_s)}, s,
               {"surge": cfg.surge.eta, "roll_rate": cfg.roll_rate.eta},
               {"surge": cfg.surge.phi, "roll_rate": cfg.roll_rate.phi})


def _step_record(scenario: str, condition: str, motion: str, run: Run, variant: str | None = None,
                 paper: dict | None = None) -> dict:
    y, target, t = run.response[motion], run.setpoint[motion], run.t
    m = step_metrics(t, y, 0.0, target)
    tail = t >= t[0] + 0.75 * (t[-1] - t[0])
    sc = sliding_condition(t, run.s[motion], run.eta[motion], run.phi[motion])
    rec = {"scenario": scenario, "condition": condition, "motion": motion}
    if variant:
        rec["variant"] = variant
    if run.saturation_share is not None:
        rec["saturation_share"] = round(run.saturation_share, 4)
    rec.update({
        "setpoint": target, "steady_error_pct": round(m.steady_error_pct, 4),
        "tracking_rms_pct": round(float(np.sqrt(np.mean((y[tail] - target) ** 2)) / abs(target) * 100.0), 4),
        "settling_time_s": round(m.settling_time_s, 2) if math.isfinite(m.settling_time_s) else None,
        "overshoot_pct": round(m.overshoot_pct, 3),
        "sliding_condition_share": round(sc.share_held, 4),
        "reaching_time_s": round(sc.reaching_time_s, 2) if math.isfinite(sc.reaching_time_s) else None,
        "reaching_bound_s": round(sc.reaching_bound_s, 2),
        "paper": paper or {},
        "definitions": {k: DEFINITIONS[k] for k in ("steady_error_pct", "settling_time_s", "overshoot_pct")},
    })
    return rec


def seed001_records(seed: int = 1, runs: dict | None = None) -> list[dict]:
    out = []
    for variant in VARIANTS:
        for cond, env in CONDITIONS.items():
            run = run_seed001(variant, env, seed)
            if runs is not None:
                runs[(variant, cond)] = run
            for motion in SEED001_SETPOINTS:
                err, settle = PAPER_TABLE2[(cond, motion)]
                rec = _step_record("seed001_table2", cond, motion, run, variant,
                                   {"steady_error_pct": err, "settling_time_s": settle, "overshoot_pct": 0.0})
                if variant == "robust":
                    rec["targets"] = dict(zip(("steady_error_pct", "overshoot_pct", "settling_time_s"),
                                              ROBUST_TARGETS[cond]))
                    rec["passed"] = (rec["settling_time_s"] is not None
                                     and all(rec[k] <= v for k, v in rec["targets"].items()))
                out.append(rec)
    return out


def seed000_records(runs: dict | None = None) -> list[dict]:
    run = run_seed000()
    if runs is not None:
        runs["seed000"] = run
    return [_step_record("seed000", "no environment", m, run, paper={"steady_error_pct_max": 1.0})
            for m in ("surge", "roll_rate")]


def seed002_records(traces: dict | None = None) -> list[dict]:
    from companion.config.controller import CONTROLLER_DIR
    from companion.config.identified import load_identified
    from companion.config.vehicle import vehicle_path
    from sitl.dps_batch import DpsScenario, gains_array, run_dps_batch
    names = ["mu_asv_ga1", "mu_asv_ga2"] + (["mu_asv_tuned"] if (CONTROLLER_DIR / "mu_asv_tuned.yaml").exists() else [])
    scenario = DpsScenario()
    res = run_dps_batch(load_vehicle("mu_asv"), load_identified(vehicle_path("mu_asv_identified")),
                        gains_array([load_controller(n).station.seed002 for n in names]), scenario, traces=True)
    if traces is not None:
        traces["seed002"] = (names, res)
    out = []
    tail = res.t >= 0.5 * res.t[-1]
    t_tick = res.t - 1.0 / scenario.rate_hz          # the surfaces are taken at each tick's start
    for i, name in enumerate(names):
        g = load_controller(name).station.seed002
        d = np.hypot(res.state[:, 0, i], res.state[:, 1, i])
        h = np.degrees(np.abs(wrap_pi(res.state[:, 2, i] - math.radians(scenario.hold_heading_deg))))
        paper = {"GA1": "favours position", "GA2": "favours heading"}.get(name[-3:].upper(), "")
        # eq. (16)-(17) have no eta: the check is the weakest sliding condition, S dS/dt <= 0
        for motion, err, unit, sigma, alpha in (("distance", d, "m", res.sigma1[:, i], g.alpha1_mm_s),
                                                 ("heading", h, "deg", res.sigma2[:, i], g.alpha2_rad_s)):
            sc = sliding_condition(t_tick, sigma, 0.0, alpha)
            key = "rms_distance_m" if motion == "distance" else "rms_heading_deg"
            out.append({"scenario": "seed002_dps", "condition": scenario.describe(), "motion": motion,
                        "gains": name, f"rms_error_{unit}": round(float(res.objectives[key][i]), 3),
                        f"p95_error_last_30s_{unit}": round(float(np.percentile(err[tail], 95)), 3),
                        "chatter_us": round(float(res.objectives["chatter_us"][i]), 2),
                        "sliding_condition_share": round(sc.share_held, 4),
                        "reaching_time_s": round(sc.reaching_time_s, 2) if math.isfinite(sc.reaching_time_s) else None,
                        "paper": {"note": paper} if paper else {}})
    return out


def evaluate(seed: int = 1, runs: dict | None = None) -> list[dict]:
    return seed001_records(seed, runs) + seed000_records(runs) + seed002_records(runs)


def text_report(records: list[dict]) -> str:
    lines = ["Definitions:"] + [f"  {k}: {v}" for k, v in DEFINITIONS.items()]
    lines.append("")
    lines.append("Seed 001 Table 2 (touristant, virtual inputs, eta = phi = 1): ours [paper]; robust: issue 10's "
                 "targets (15 m/s: <= 0.5 %, <= 2 %, <= 15 s; 23 m/s: <= 1 %, <= 5 %, <= 20 s)")
    lines.append(f"  {'variant':<10} {'condition':<26} {'motion':<6} {'steady %':>17} {'settling s':>15} "
                 f"{'overshoot %':>12} {'rms %':>7} {'sliding':>7} {'reach s (bound)':>16} {'sat %':>6}")
    for r in records:
        if r["scenario"] != "seed001_table2":
            continue
        p = r["paper"]
        settle = f"{r['settling_time_s']:.2f}" if r["settling_time_s"] is not None else "inf"
        reach = f"{r['reaching_time_s']}" if r["reaching_time_s"] is not None else "never"
        lines.append(f"  {r['variant']:<10} {r['condition']:<26} {r['motion']:<6} "
                     f"{r['steady_error_pct']:>8.3f} [{p['steady_error_pct']:>5.2f}] {settle:>6} [{p['settling_time_s']:>5.1f}] "
                     f"{r['overshoot_pct']:>8.2f} [0] {r['tracking_rms_pct']:>7.3f} {r['sliding_condition_share']:>7.2f} "
                     f"{reach:>6} ({r['reaching_bound_s']:.2f}) {100 * r['saturation_share']:>6.1f}"
                     + ("" if "passed" not in r else "  pass" if r["passed"] else "  FAIL"))
    lines.append("")
    lines.append("Seed 000 (auv_2dof, companion pipeline): claim steady error <= 1 %")
    for r in records:
        if r["scenario"] == "seed000":
            lines.append(f"  {r['motion']:<10} steady {r['steady_error_pct']:.3f} %  settling {r['settling_time_s']} s  "
                         f"overshoot {r['overshoot_pct']:.2f} %  sliding {r['sliding_condition_share']:.2f}  "
                         f"reach {r['reaching_time_s']} s (bound {r['reaching_bound_s']} s)")
    lines.append("")
    dps = [r for r in records if r["scenario"] == "seed002_dps"]
    if dps:
        lines.append(f"Seed 002 simple DPS (mu_asv): {dps[0]['condition']}")
        lines.append(f"  {'gains':<14} {'rms dist m':>10} {'p95 m':>7} {'rms hdg deg':>11} {'p95 deg':>8} "
                     f"{'chatter us':>10} {'sliding d/h':>12}")
        by = {}
        for r in dps:
            by.setdefault(r["gains"], {})[r["motion"]] = r
        for name, m in by.items():
            dd, hh = m["distance"], m["heading"]
            lines.append(f"  {name:<14} {dd['rms_error_m']:>10.3f} {dd['p95_error_last_30s_m']:>7.3f} "
                         f"{hh['rms_error_deg']:>11.2f} {hh['p95_error_last_30s_deg']:>8.2f} {dd['chatter_us']:>10.2f} "
                         f"{dd['sliding_condition_share']:>5.2f}/{hh['sliding_condition_share']:.2f}")
    return "\n".join(lines)


def _save(fig, path: Path) -> Path:
    import matplotlib.pyplot as plt
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def plot(runs: dict, directory: Path) -> list[Path]:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    directory.mkdir(parents=True, exist_ok=True)
    written = []
    units = {"surge": "u (m/s)", "sway": "v (m/s)", "yaw": "r (rad/s)"}
    for variant in VARIANTS:
        fig, axes = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
        for ax, motion in zip(axes, SEED001_SETPOINTS):
            for cond in CONDITIONS:
                run = runs[(variant, cond)]
                ax.plot(run.t, run.response[motion], label=cond, lw=1)
            ax.axhline(SEED001_SETPOINTS[motion], color="k", ls=":", lw=0.8)
            ax.set_ylabel(units[motion])
            ax.set_title(f"{motion}", fontsize=9)
        axes[0].legend(fontsize=8)
        axes[-1].set_xlabel("time (s)")
        knows = {"paper": "knows", "realistic": "does not know", "robust": "estimates"}[variant]
        fig.suptitle(f"Seed 001 touristant SMC, {variant} variant (controller {knows} wind and waves)")
        written.append(_save(fig, directory / f"seed001_{variant}.png"))
    run = runs["seed000"]
    fig, axes = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
    axes[0].plot(run.t, run.response["surge"])
    axes[0].axhline(run.setpoint["surge"], color="k", ls=":")
    axes[0].set_ylabel("u (m/s)")
    axes[1].plot(run.t, np.degrees(run.response["roll_rate"]))
    axes[1].axhline(math.degrees(run.setpoint["roll_rate"]), color="k", ls=":")
    axes[1].set_ylabel("p (deg/s)")
    axes[1].set_xlabel("time (s)")
    fig.suptitle("Seed 000 auv_2dof: surge and roll-rate SMC")
    written.append(_save(fig, directory / "seed000_auv.png"))
    names, res = runs["seed002"]
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 5))
    for i, name in enumerate(names):
        ax1.plot(res.state[:, 1, i], res.state[:, 0, i], lw=1, label=name)
        ax2.plot(res.t, np.degrees(res.state[:, 2, i]), lw=1, label=name)
    ax1.plot([0], [0], "k+", ms=14)
    ax1.set_xlabel("east (m)")
    ax1.set_ylabel("north (m)")
    ax1.set_aspect("equal", adjustable="datalim")
    ax1.set_title("track chart (hold at +)")
    ax1.legend(fontsize=8)
    ax2.set_xlabel("time (s)")
    ax2.set_ylabel("heading (deg)")
    ax2.set_title("heading (hold 0)")
    fig.suptitle("Seed 002 simple DPS on the mu_asv, wind 10 m/s, Hs 0.3 m")
    written.append(_save(fig, directory / "seed002_dps.png"))
    return written


def add_evaluate_parser(sub) -> None:
    p = sub.add_parser("evaluate", help="reproduce the seed papers' closed-loop results in simulation")
    p.add_argument("--json", action="store_true", help="print one record per scenario, condition and motion")
    p.add_argument("--plot", metavar="DIR", help="write the papers' figures as PNG into DIR")
    p.add_argument("--seed", type=int, default=1, help="seed of the simulated sea")
    p.add_argument("--campaign", type=int, metavar="N",
                   help="instead: the robustness campaign, N random cases per vehicle (sitl/campaign.py)")
    p.add_argument("--vehicles", default="mu_asv,touristant,otter,auv_2dof",
                   help="with --campaign: comma-separated vehicles")
    p.add_argument("--out", metavar="DIR", help="with --campaign: write campaign.json and pass_rate.png here, and "
                   "results.jsonl as chunks finish (a rerun with the same DIR resumes from it)")
    p.add_argument("--cluster", metavar="ADDRESS", help="with --campaign: run on the Dask scheduler at ADDRESS "
                   "(tcp://host:8786; default: $DASK_SCHEDULER_ADDRESS, else a local cluster on this machine's cores)")
    p.add_argument("--workers", type=int, metavar="N", help="with --campaign: local workers (1: this process only)")
    p.add_argument("--chunk", type=int, metavar="CASES", help="with --campaign: cases per task (default: about 4 "
                   "chunks per worker, at most 8)")
    p.add_argument("--bench", action="store_true", help="with --campaign: cases/s in one process and on --workers "
                   "(default 2) Dask workers, their ratio and the overhead per chunk")
    p.add_argument("--ideal", metavar="PARTS", help="with --campaign: take these out of every case, comma-separated "
                   "(sensors, delay, plant, waves, wind, current): what the failures owe to each")
    p.set_defaults(func=_cmd_evaluate)


def _cmd_evaluate(args) -> int:
    if args.ideal is not None and args.campaign is None:
        print("sitl evaluate: --ideal is for the campaign: add --campaign N", file=sys.stderr)
        return 2
    if args.campaign is not None:
        from sitl.campaign import VEHICLES, cmd_campaign, parse_ideal
        vehicles = [v for v in args.vehicles.split(",") if v]
        unknown = [v for v in vehicles if v not in VEHICLES]
        if unknown or args.campaign < 1:
            print(f"sitl evaluate: --campaign needs N >= 1 and vehicles among {', '.join(VEHICLES)}", file=sys.stderr)
            return 2
        if (args.workers is not None and args.workers < 1) or (args.chunk is not None and args.chunk < 1):
            print("sitl evaluate: --workers and --chunk need N >= 1", file=sys.stderr)
            return 2
        try:
            ideal = parse_ideal(args.ideal) if args.ideal is not None else frozenset()
        except ValueError as exc:
            print(f"sitl evaluate: {exc}", file=sys.stderr)
            return 2
        return cmd_campaign(args.campaign, vehicles, args.json, args.out, args.seed, args.workers, args.cluster,
                            args.chunk, args.bench, ideal)
    runs: dict = {}
    records = evaluate(args.seed, runs)
    if args.json:
        print(json.dumps(records, indent=1))
    else:
        print(text_report(records))
    if args.plot:
        for p in plot(runs, Path(args.plot)):
            if not args.json:
                print(f"wrote {p}")
    return 0
