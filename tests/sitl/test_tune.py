"""sitl tune: NSGA-II wiring on a problem with a known answer, and a small real search."""
import math

import numpy as np
import pytest

from companion.config.controller import Controller
from companion.config.identified import load_identified
from companion.config.schema import load_yaml_file, parse_section
from companion.config.vehicle import load_vehicle, vehicle_path
from sitl.closed_loop import run_closed_loop
from sitl.dps_batch import GAIN_NAMES, DpsScenario
from sitl.tune import bench, controller_yaml, dominates, tune

TARGET_LOG10 = {"k1": -2.0, "alpha1_mm_s": 0.5, "s11_s": 0.2, "s12_s2": -1.0, "alpha2_rad_s": -0.5, "s21_per_s": 0.3}


def _known_front(gains):
    """Pareto set: every gain at its target, log10(k2) anywhere in [0, 1]."""
    rest = sum((np.log10(gains[k]) - v) ** 2 for k, v in TARGET_LOG10.items())
    lk2 = np.log10(gains["k2"])
    return np.column_stack([lk2 ** 2 + rest, (lk2 - 1.0) ** 2 + rest, rest])


def test_finds_a_known_pareto_set_and_is_reproducible():
    a = tune(None, None, population=40, generations=60, seed=7, progress=False, evaluate=_known_front)
    for g in a.gains:
        for k, v in TARGET_LOG10.items():
            assert math.log10(getattr(g, k)) == pytest.approx(v, abs=0.15), k
        assert -0.1 <= math.log10(g.k2) <= 1.1
    spread = [math.log10(g.k2) for g in a.gains]
    assert max(spread) - min(spread) > 0.7          # the whole front, not one point of it
    b = tune(None, None, population=40, generations=60, seed=7, progress=False, evaluate=_known_front)
    assert np.array_equal(a.objectives, b.objectives)


def test_dominates():
    assert dominates(np.array([1.0, 2.0, 3.0]), np.array([1.0, 2.5, 3.0]))
    assert not dominates(np.array([1.0, 2.0, 3.0]), np.array([1.0, 2.0, 3.0]))
    assert not dominates(np.array([0.5, 2.0, 3.1]), np.array([1.0, 2.0, 3.0]))


@pytest.fixture(scope="module")
def vehicles():
    return load_vehicle("mu_asv"), load_identified(vehicle_path("mu_asv_identified"))


def test_small_search_dominates_the_papers_sets_and_writes_a_runnable_file(vehicles, tmp_path):
    plant, model = vehicles
    sc = DpsScenario()
    r = tune(plant, model, sc, population=24, generations=4, seed=1, progress=False)
    assert set(r.paper) == {"mu_asv_ga1", "mu_asv_ga2"}
    assert r.dominated["mu_asv_ga1"] and r.dominated["mu_asv_ga2"]
    # the written set, re-evaluated, dominates both on the scenario's sea
    own = r.verification[sc.seed]
    assert dominates(own["chosen"], own["mu_asv_ga1"]) and dominates(own["chosen"], own["mu_asv_ga2"])
    p = tmp_path / "tuned.yaml"
    p.write_text(controller_yaml(r, sc, 1, 24))
    cfg = parse_section(Controller, load_yaml_file(p), p)
    assert cfg.station.law == "seed002"
    assert all(getattr(cfg.station.seed002, k) == getattr(r.gains[r.chosen], k) for k in GAIN_NAMES)
    # the companion's pipeline runs the file and reproduces the quoted distance objective (to
    # round-off amplified by the closed loop's sensitivity: the batch uses numpy's sin/cos)
    tr = run_closed_loop(plant, model, cfg, sc.mission(), sc.environment, seed=sc.seed,
                         initial_state=sc.initial_state(), plant_dt_s=sc.plant_dt_s)
    d = np.hypot(tr.state[:, 0], tr.state[:, 1])
    assert np.sqrt(np.mean(d ** 2)) == pytest.approx(own["chosen"][0], rel=1e-4)


def test_bench_record(vehicles):
    plant, model = vehicles
    rec = bench(plant, model, DpsScenario(duration_s=5.0), candidates=20, repeats=1, one_by_one=1)
    assert rec["candidates"] == 20 and rec["seconds_per_generation"] > 0 and rec["speedup_vs_one_by_one"] > 0


def test_finds_the_known_best_heading_gain_on_the_vessel(vehicles):
    """One free gain on the real batch: S21 of eq. (17), turning the mu_asv 30 deg in calm water.
    The answer is known from a dense grid (too small: the bow thruster stays in its dead band;
    too large: bang-bang overshoot); the search must land on it."""
    from companion.config.controller import load_controller
    from sitl.dps_batch import gains_array, run_dps_batch
    from sitl.environment import EnvironmentConfig
    plant, model = vehicles
    sc = DpsScenario(duration_s=20.0, environment=EnvironmentConfig(), start_north_m=0.0, start_heading_deg=30.0)
    base = load_controller("mu_asv_tuned").station.seed002

    def heading_only(gains):
        n = len(gains["s21_per_s"])
        g = gains_array([base] * n)
        g["s21_per_s"] = gains["s21_per_s"]
        h = run_dps_batch(plant, model, g, sc).objectives["rms_heading_deg"]
        return np.column_stack([h, h, h])

    grid = np.logspace(-2, 1.5, 150)
    h_grid = heading_only({"s21_per_s": grid})[:, 0]
    best_s21, best_h = grid[np.argmin(h_grid)], h_grid.min()
    assert 0.5 < best_s21 < 5.0 and best_h < 10.0       # an interior optimum, well below the 30 deg start
    r = tune(None, None, population=16, generations=10, seed=3, progress=False, evaluate=heading_only)
    i = int(np.argmin(r.objectives[:, 0]))
    assert r.objectives[i, 0] <= best_h * 1.02
    assert r.gains[i].s21_per_s == pytest.approx(best_s21, rel=0.25)


@pytest.mark.parametrize("argv, needle", [(["--seas", "0"], "--seas >= 1"), (["--seas", "2", "--quantile", "1.5"],
                                                                             "--quantile between 0 and 1"),
                                          (["--workers", "0"], "--workers and --chunk need N >= 1")])
def test_tune_refuses_bad_sea_and_engine_options_in_one_line(argv, needle, capsys):
    from sitl.cli import main
    assert main(["tune", *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and needle in err
