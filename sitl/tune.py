"""``sitl tune``: multi-objective genetic search (pymoo NSGA-II) over seed 002's DPS gains.

Seed 002 tuned one gain set at a time and found two sub-optimal ones (GA1 good at position,
GA2 at heading).  Here NSGA-II keeps the whole Pareto front of three objectives on one
scenario (``sitl.dps_batch``): RMS distance from the point, RMS heading error, and PWM
chatter (mean |change of PWM| per tick, us, over the thrusters: SMC chattering wears them).
A generation is one vectorised batch.  Decision variables are log10 of the gains (they span
decades: GA2's alpha1 is 1.6e-5, its K2 11.8).  Seeded: the same seed gives the same front.
"""
from __future__ import annotations

import json
import statistics
import time
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from companion.config.controller import Seed002Dps, load_controller
from companion.config.identified import IdentifiedVehicle
from companion.config.vehicle import Vehicle
from sitl.dps_batch import GAIN_NAMES, OBJECTIVES, DpsScenario, gains_array, run_dps_batch

# log10 bounds of the search, wide around the paper's sets (Tables 5-6)
LOG10_BOUNDS = {
    "k1": (-5.0, 0.0), "alpha1_mm_s": (-6.0, 4.0), "s11_s": (-3.0, 2.0), "s12_s2": (-4.0, 2.0),
    "k2": (-2.0, 1.5), "alpha2_rad_s": (-3.0, 1.0), "s21_per_s": (-2.0, 1.5),
}
PAPER_SETS = ("mu_asv_ga1", "mu_asv_ga2")


def dominates(a: np.ndarray, b: np.ndarray) -> bool:
    """a no worse than b on every objective and better on one (minimisation)."""
    return bool(np.all(a <= b) and np.any(a < b))


@dataclass
class TuneResult:
    gains: list[Seed002Dps]        # the Pareto front's gain sets
    objectives: np.ndarray         # (n_front, 3), OBJECTIVES
    paper: dict[str, np.ndarray]   # GA1/GA2 objectives on the same scenario
    chosen: int                    # index into the front
    dominated: dict[str, list[int]]  # paper set -> front members that dominate it
    generations: int
    seconds_per_generation: float
    # the chosen set as written (6 digits) against GA1/GA2, re-evaluated on the scenario's sea
    # and on others: sea seed -> {"chosen" | paper name: objectives}
    verification: dict[int, dict[str, np.ndarray]] = field(default_factory=dict)
    seas: int = 1                  # the objectives are over this many seas (seed, seed + 1, ...)
    quantile: float | None = None  # of the seas' objectives; None: their mean
    # the whole front and GA1/GA2 on seas not tuned on, aggregated the same way:
    # {"seas": [...], "front": (n_front, 3), "paper": {name: (3,)}, "dominating": {name: [front index]}}
    held_out: dict = field(default_factory=dict)

    def dominated_seas(self, paper_name: str) -> list[int]:
        return [sea for sea, v in self.verification.items() if dominates(v["chosen"], v[paper_name])]


def _to_gains(x_log10: np.ndarray) -> dict[str, np.ndarray]:
    return {k: 10.0 ** x_log10[:, i] for i, k in enumerate(GAIN_NAMES)}


def _objective_matrix(res) -> np.ndarray:
    return np.column_stack([res.objectives[k] for k in OBJECTIVES])


def evaluate_paper_sets(plant: Vehicle, model: IdentifiedVehicle, scenario: DpsScenario,
                        evaluate=None) -> dict[str, np.ndarray]:
    sets = [load_controller(n).station.seed002 for n in PAPER_SETS]
    if evaluate is None:
        f = _objective_matrix(run_dps_batch(plant, model, gains_array(sets), scenario))
    else:
        f = evaluate(gains_array(sets))
    return {name: f[i] for i, name in enumerate(PAPER_SETS)}


def sea_evaluator(plant: Vehicle, model: IdentifiedVehicle, scenario: DpsScenario, seeds: list[int],
                  quantile: float | None = None, engine=None, chunk: int | None = None):
    """gains {name: (N,)} -> (N, 3): the objectives on each sea of ``seeds`` (one vectorised
    batch per sea and slice of ``chunk`` candidates: a task of ``sitl.batch_eval``), their mean
    or ``quantile`` over the seas.  The same bits on any engine and any chunking."""
    from sitl.batch_eval import aggregate, assemble, dps_chunks
    from sitl.engine import InProcess, run_chunks
    eng = engine or InProcess()

    def evaluate(gains):
        chunks, where = dps_chunks(plant, model, gains, scenario, seeds, chunk)
        return aggregate(assemble(run_chunks(eng, chunks), where, len(seeds), len(gains["k1"])), quantile)
    return evaluate


def choose(front: np.ndarray, paper: dict[str, np.ndarray]) -> tuple[int, dict[str, list[int]]]:
    """Prefer a member that dominates a paper set; among those (or all), the one nearest the
    ideal point in objectives normalised by the front's range."""
    dominated = {name: [i for i in range(len(front)) if dominates(front[i], f)] for name, f in paper.items()}
    pool = sorted({i for idx in dominated.values() for i in idx}) or list(range(len(front)))
    lo, hi = front.min(axis=0), front.max(axis=0)
    norm = (front[pool] - lo) / np.where(hi > lo, hi - lo, 1.0)
    return pool[int(np.argmin(np.linalg.norm(norm, axis=1)))], dominated


def tune(plant: Vehicle, model: IdentifiedVehicle, scenario: DpsScenario = DpsScenario(), population: int = 200,
         generations: int = 20, seed: int = 1, progress: bool = True, evaluate=None, seas: int = 1,
         quantile: float | None = None, engine=None, chunk: int | None = None, held_out_seas: int = 3) -> TuneResult:
    """``evaluate`` (default: the DPS batch) maps gains {name: (N,)} to an (N, 3) objective matrix.
    The default optimises each objective's mean (or ``quantile``) over ``seas`` seas, seeds
    scenario.seed ... + seas - 1, on ``engine`` (``sitl.engine``; default this process), and
    re-checks the front, the chosen set and GA1/GA2 on ``held_out_seas`` seas after those."""
    from sitl.batch_eval import sea_seeds
    from pymoo.algorithms.moo.nsga2 import NSGA2
    from pymoo.core.callback import Callback
    from pymoo.core.problem import Problem
    from pymoo.optimize import minimize
    from tqdm import tqdm

    compare_paper = evaluate is None
    if evaluate is None:
        evaluate = sea_evaluator(plant, model, scenario, sea_seeds(scenario, seas), quantile, engine, chunk)
    xl = np.array([LOG10_BOUNDS[k][0] for k in GAIN_NAMES])
    xu = np.array([LOG10_BOUNDS[k][1] for k in GAIN_NAMES])
    timings: list[float] = []

    class DpsProblem(Problem):
        def __init__(self):
            super().__init__(n_var=len(GAIN_NAMES), n_obj=len(OBJECTIVES), xl=xl, xu=xu)

        def _evaluate(self, x, out, *args, **kwargs):
            t0 = time.perf_counter()
            out["F"] = evaluate(_to_gains(np.atleast_2d(x)))
            timings.append(time.perf_counter() - t0)

    bar = tqdm(total=generations, desc="sitl tune", unit="gen", disable=not progress)

    class Progress(Callback):
        def notify(self, algorithm):
            f = algorithm.opt.get("F")
            bar.set_postfix(front=len(f), best_m=f"{f[:, 0].min():.2f}", best_deg=f"{f[:, 1].min():.1f}")
            bar.update(1)

    res = minimize(DpsProblem(), NSGA2(pop_size=population), ("n_gen", generations), seed=seed,
                   callback=Progress(), verbose=False)
    bar.close()
    x = np.atleast_2d(res.X)
    front = np.atleast_2d(res.F)
    order = np.argsort(front[:, 0])
    x, front = x[order], front[order]
    # 6 significant digits: what the YAML holds, so the file reproduces the numbers quoted
    gains = [Seed002Dps(**{k: float(f"{10.0 ** x[i, j]:.6g}") for j, k in enumerate(GAIN_NAMES)})
             for i in range(len(x))]
    paper = evaluate_paper_sets(plant, model, scenario, evaluate) if compare_paper else {}
    chosen, dominated = choose(front, paper)
    result = TuneResult(gains, front, paper, chosen, dominated, generations, statistics.median(timings),
                        seas=seas, quantile=quantile)
    if compare_paper:
        result.verification = verify(plant, model, gains[chosen], scenario, held_out_seas, seas, engine)
        result.held_out = recheck_front(plant, model, gains, scenario, sea_seeds(scenario, held_out_seas, seas),
                                        quantile, engine)
    return result


def verify(plant: Vehicle, model: IdentifiedVehicle, chosen: Seed002Dps, scenario: DpsScenario,
           extra_seas: int = 3, seas: int = 1, engine=None) -> dict[int, dict[str, np.ndarray]]:
    """The heading objective moves by several % for gain changes of 1e-6 (the bow thruster's
    dead band and bang-bang phases make the closed loop sensitive), so a front member can be
    lucky on one sea: re-evaluate the chosen set and GA1/GA2 on each sea tuned on and on
    ``extra_seas`` others."""
    from sitl.batch_eval import dps_chunks
    from sitl.engine import InProcess, run_chunks
    sets = [chosen] + [load_controller(n).station.seed002 for n in PAPER_SETS]
    seeds = list(range(scenario.seed, scenario.seed + seas + extra_seas))
    chunks, _ = dps_chunks(plant, model, gains_array(sets), scenario, seeds)
    fs = run_chunks(engine or InProcess(), chunks)
    return {sea: {"chosen": f[0], **{n: f[i + 1] for i, n in enumerate(PAPER_SETS)}} for sea, f in zip(seeds, fs)}


def recheck_front(plant: Vehicle, model: IdentifiedVehicle, front: list[Seed002Dps], scenario: DpsScenario,
                  seeds: list[int], quantile: float | None = None, engine=None) -> dict:
    """The whole front (as written, 6 digits) and GA1/GA2 on seas the search never saw, with
    the same statistic over them: which members still dominate a paper set."""
    if not seeds:
        return {}
    sets = front + [load_controller(n).station.seed002 for n in PAPER_SETS]
    f = sea_evaluator(plant, model, scenario, seeds, quantile, engine)(gains_array(sets))
    paper = {n: f[len(front) + i] for i, n in enumerate(PAPER_SETS)}
    return {"seas": list(seeds), "front": f[:len(front)], "paper": paper,
            "dominating": {n: [i for i in range(len(front)) if dominates(f[i], p)] for n, p in paper.items()}}


def improvement_pct(better: np.ndarray, worse: np.ndarray) -> list[float]:
    return [float((w - b) / w * 100.0) if w > 0 else 0.0 for b, w in zip(better, worse)]


def front_table(result: TuneResult) -> str:
    lines = [f"{'':>4} {'rms dist m':>10} {'rms hdg deg':>11} {'chatter us':>10}  "
             + " ".join(f"{k:>11}" for k in GAIN_NAMES)]
    for name, f in result.paper.items():
        g = load_controller(name).station.seed002
        lines.append(f"{name[-3:].upper():>4} {f[0]:10.3f} {f[1]:11.2f} {f[2]:10.2f}  "
                     + " ".join(f"{getattr(g, k):11.4g}" for k in GAIN_NAMES))
    for i, (g, f) in enumerate(zip(result.gains, result.objectives)):
        mark = "*" if i == result.chosen else " "
        dom = "".join(n[-1] for n, idx in result.dominated.items() if i in idx)
        lines.append(f"{mark}{i:>3} {f[0]:10.3f} {f[1]:11.2f} {f[2]:10.2f}  "
                     + " ".join(f"{getattr(g, k):11.4g}" for k in GAIN_NAMES) + (f"  dominates GA{','.join(dom)}" if dom else ""))
    return "\n".join(lines)


def controller_yaml(result: TuneResult, scenario: DpsScenario, seed: int, population: int) -> str:
    g = result.gains[result.chosen]
    own = result.verification.get(scenario.seed)
    f = own["chosen"] if own else result.objectives[result.chosen]
    claims = []
    for name in result.paper:
        if own and dominates(f, own[name]):
            pct = improvement_pct(f, own[name])
            claims.append(f"dominates {name[-3:].upper()} (" + ", ".join(
                f"{k} {p:+.0f} %" for k, p in zip(OBJECTIVES, pct)) + " better), on "
                f"{len(result.dominated_seas(name))} of {len(result.verification)} seas")
    gains = ", ".join(f"{k}: {getattr(g, k):.6g}" for k in GAIN_NAMES)
    return (f"name: mu_asv_tuned\nprofile: station-keeping\nrate_hz: {scenario.rate_hz:g}\nsource: >\n"
            f"  Written by sitl tune (NSGA-II, population {population}, {result.generations} generations, seed {seed})\n"
            f"  on: {scenario.describe()}.\n"
            f"  Objectives: rms distance {f[0]:.3f} m, rms heading {f[1]:.2f} deg, chatter {f[2]:.2f} us/tick"
            + (f"; {'; '.join(claims)}" if claims else "") + ".\n"
            f"  Runs on the identified first-order vehicle (mu_asv_identified).\n"
            f"station:\n  law: seed002\n  seed002: {{{gains}}}\n"
            "safety: {on_cannot_hold: warn}   # the paper's law, for comparison: warned about, not stopped\n")


def plot_front(result: TuneResult, path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    f = result.objectives
    fig, ax = plt.subplots(figsize=(7, 5))
    sc = ax.scatter(f[:, 0], f[:, 1], c=f[:, 2], cmap="viridis", s=18, label="Pareto front")
    fig.colorbar(sc, ax=ax, label="PWM chatter (us/tick)")
    for k, (name, p) in enumerate(result.paper.items()):
        ax.scatter([p[0]], [p[1]], marker="X", s=90, color="red")
        ax.annotate(f"{name[-3:].upper()} ({p[2]:.1f} us)", (p[0], p[1]), textcoords="offset points",
                    xytext=(-70, 8 - 20 * k))
    c = f[result.chosen]
    ax.scatter([c[0]], [c[1]], marker="*", s=200, color="black", label="chosen")
    ax.set_xlabel("RMS distance from the point (m)")
    ax.set_ylabel("RMS heading error (deg)")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_title("mu_asv station keeping: NSGA-II front, seed 002's GA1/GA2")
    ax.legend(loc="center right")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def bench(plant: Vehicle, model: IdentifiedVehicle, scenario: DpsScenario = DpsScenario(), candidates: int = 200,
          repeats: int = 3, one_by_one: int = 3, seed: int = 1) -> dict:
    """One generation in one batch against the same candidates through the companion's lockstep
    pipeline one at a time (``sitl.closed_loop``), the way one would evaluate without a batch."""
    from sitl.closed_loop import run_closed_loop
    rng = np.random.default_rng(seed)
    lo = np.array([LOG10_BOUNDS[k][0] for k in GAIN_NAMES])
    hi = np.array([LOG10_BOUNDS[k][1] for k in GAIN_NAMES])
    gains = _to_gains(lo + (hi - lo) * rng.random((candidates, len(GAIN_NAMES))))
    batch_s = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        run_dps_batch(plant, model, gains, scenario)
        batch_s.append(time.perf_counter() - t0)
    ga1 = load_controller("mu_asv_ga1")
    mission, x0 = scenario.mission(), scenario.initial_state()
    single_s = []
    for i in range(one_by_one):
        g = Seed002Dps(**{k: float(v[i]) for k, v in gains.items()})
        cfg = replace(ga1, rate_hz=scenario.rate_hz, station=replace(ga1.station, seed002=g))
        t0 = time.perf_counter()
        run_closed_loop(plant, model, cfg, mission, scenario.environment, seed=scenario.seed, initial_state=x0,
                        plant_dt_s=scenario.plant_dt_s)
        single_s.append(time.perf_counter() - t0)
    per_gen = statistics.median(batch_s)
    return {"candidates": candidates, "seconds_per_generation": round(per_gen, 3),
            "speedup_vs_one_by_one": round(statistics.median(single_s) * candidates / per_gen, 1),
            "one_by_one_seconds_per_candidate": round(statistics.median(single_s), 3),
            "simulated_s": scenario.duration_s, "control_hz": scenario.rate_hz, "repeats": repeats}


def _held_out_json(result: TuneResult) -> dict:
    h = result.held_out
    if not h:
        return {}
    chosen = h["front"][result.chosen]
    return {"seas": h["seas"], "statistic": "mean" if result.quantile is None else f"quantile {result.quantile:g}",
            "chosen": dict(zip(OBJECTIVES, map(float, chosen))),
            "paper": {k: dict(zip(OBJECTIVES, map(float, v))) for k, v in h["paper"].items()},
            "chosen_dominates": {k: dominates(chosen, v) for k, v in h["paper"].items()},
            "front_members_dominating": {k: len(v) for k, v in h["dominating"].items()}}


def add_tune_parser(sub) -> None:
    p = sub.add_parser("tune", help="NSGA-II search of seed 002's DPS gains on the simulated mu_asv")
    p.add_argument("--population", type=int, default=200)
    p.add_argument("--generations", type=int, default=20)
    p.add_argument("--seed", type=int, default=1, help="search seed (the sea's seed is the scenario's)")
    p.add_argument("--out", default="out/tune", help="directory for the front (CSV, PNG) and the chosen YAML")
    p.add_argument("--bench", action="store_true", help="time one generation instead of tuning")
    p.add_argument("--json", action="store_true", help="print the result (or the bench) as JSON")
    p.add_argument("--seas", type=int, default=1, help="optimise over N seas (seeds: the scenario's and the next "
                   "N-1); the front is re-checked on 3 seas after those")
    p.add_argument("--quantile", type=float, metavar="Q", help="with --seas: optimise the Q quantile (0-1) of each "
                   "objective over the seas instead of the mean")
    p.add_argument("--cluster", metavar="ADDRESS", help="run the batches on the Dask scheduler at ADDRESS (default: "
                   "$DASK_SCHEDULER_ADDRESS, else a local cluster when there are several seas, else this process)")
    p.add_argument("--workers", type=int, metavar="N", help="local workers (1: this process only)")
    p.add_argument("--chunk", type=int, metavar="CANDIDATES", help="candidates per vectorised batch (default: the "
                   "whole population: a batch of 100 costs what one of 200 does, so split the seas, not the "
                   "candidates)")
    p.set_defaults(func=_cmd_tune)


def _cmd_tune(args) -> int:
    import sys

    from companion.config.identified import load_identified
    from companion.config.vehicle import load_vehicle, vehicle_path
    plant, model = load_vehicle("mu_asv"), load_identified(vehicle_path("mu_asv_identified"))
    if args.bench:
        rec = bench(plant, model)
        print(json.dumps(rec) if args.json else "\n".join(f"{k}: {v}" for k, v in rec.items()))
        return 0
    if args.population < 4 or args.generations < 1:
        print("sitl tune: --population >= 4 and --generations >= 1", file=sys.stderr)
        return 2
    if args.seas < 1 or (args.quantile is not None and not 0.0 <= args.quantile <= 1.0):
        print("sitl tune: --seas >= 1 and --quantile between 0 and 1 (0.9: the 90th-percentile sea)", file=sys.stderr)
        return 2
    if (args.workers is not None and args.workers < 1) or (args.chunk is not None and args.chunk < 1):
        print("sitl tune: --workers and --chunk need N >= 1", file=sys.stderr)
        return 2
    from sitl.engine import open_engine
    scenario = DpsScenario()
    per_sea = -(-args.population // (args.chunk or args.population))
    try:
        with open_engine(args.cluster, args.workers, chunks=args.seas * per_sea) as engine:
            result = tune(plant, model, scenario, args.population, args.generations, args.seed,
                          progress=sys.stderr.isatty(), seas=args.seas, quantile=args.quantile, engine=engine,
                          chunk=args.chunk)
    except OSError as exc:
        print(f"sitl tune: {exc} (is the cluster running? start it with `dask scheduler`)", file=sys.stderr)
        return 2
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "mu_asv_tuned.yaml").write_text(controller_yaml(result, scenario, args.seed, args.population))
    with open(out / "front.csv", "w") as fh:
        fh.write(",".join(OBJECTIVES + GAIN_NAMES) + "\n")
        for g, f in zip(result.gains, result.objectives):
            fh.write(",".join(f"{v:.6g}" for v in list(f) + [getattr(g, k) for k in GAIN_NAMES]) + "\n")
    plot_front(result, out / "front.png")
    verification = {str(sea): {k: dict(zip(OBJECTIVES, map(float, v))) for k, v in objs.items()}
                    for sea, objs in result.verification.items()}
    summary = {"scenario": scenario.describe(), "front_size": len(result.gains),
               "seconds_per_generation": round(result.seconds_per_generation, 3),
               "chosen_gains": {k: getattr(result.gains[result.chosen], k) for k in GAIN_NAMES},
               "verification": verification,
               "chosen_dominates_on_seas": {k: result.dominated_seas(k) for k in result.paper},
               "front_members_dominating": {k: len(v) for k, v in result.dominated.items()},
               "yaml": str(out / "mu_asv_tuned.yaml"),
               "seas": result.seas, "statistic": "mean" if result.quantile is None else f"quantile {result.quantile:g}",
               "held_out": _held_out_json(result)}
    if args.json:
        print(json.dumps(summary, indent=1))
    else:
        print(f"scenario: {scenario.describe()}")
        print(front_table(result))
        print("chosen set re-evaluated as written (sea seed: chosen | GA1 | GA2; rms m, rms deg, chatter us):")
        for sea, objs in result.verification.items():
            print(f"  sea {sea}: " + " | ".join(" ".join(f"{x:.3g}" for x in v) for v in objs.values()))
        print(f"chosen dominates GA1 on seas {result.dominated_seas('mu_asv_ga1')}, "
              f"GA2 on seas {result.dominated_seas('mu_asv_ga2')}")
        h = _held_out_json(result)
        if h:
            c = h["chosen"]
            print(f"held-out seas {h['seas']} ({h['statistic']} over them): chosen {c['rms_distance_m']:.3g} m, "
                  f"{c['rms_heading_deg']:.3g} deg, {c['chatter_us']:.3g} us; front members still "
                  f"dominating GA1 {h['front_members_dominating']['mu_asv_ga1']} of {len(result.gains)}, "
                  f"GA2 {h['front_members_dominating']['mu_asv_ga2']}")
        print(f"wrote {out / 'mu_asv_tuned.yaml'}, {out / 'front.csv'}, {out / 'front.png'}")
    return 0
