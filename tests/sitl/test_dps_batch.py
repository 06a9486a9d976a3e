"""The tuner's batch evaluates exactly what the companion runs, on the plant's physics."""
import numpy as np
import pytest

from companion.config.controller import load_controller
from companion.config.identified import load_identified
from companion.config.vehicle import load_vehicle, vehicle_path
from sitl.closed_loop import run_closed_loop
from sitl.dps_batch import DpsScenario, gains_array, run_dps_batch

NAMES = ("mu_asv_ga1", "mu_asv_ga2", "mu_asv_tuned")


@pytest.fixture(scope="module")
def setup():
    return load_vehicle("mu_asv"), load_identified(vehicle_path("mu_asv_identified"))


def _pipeline_run(plant, model, name, sc, dt):
    return run_closed_loop(plant, model, load_controller(name), sc.mission(), sc.environment, seed=sc.seed,
                           initial_state=sc.initial_state(), plant_dt_s=dt)


def test_batch_equals_the_companion_pipeline_one_by_one(setup):
    plant, model = setup
    sc = DpsScenario(duration_s=20.0)
    res = run_dps_batch(plant, model, gains_array([load_controller(n).station.seed002 for n in NAMES]), sc,
                        traces=True)
    for i, name in enumerate(NAMES):
        tr = _pipeline_run(plant, model, name, sc, sc.plant_dt_s)
        assert tr.state.shape == res.state[:, :, i].shape
        assert np.max(np.abs(tr.state - res.state[:, :, i])) < 1e-9, name
        assert np.max(np.abs(tr.pwm - res.pwm[:, i, :])) < 1e-9, name
        d = np.hypot(tr.state[:, 0], tr.state[:, 1])
        assert res.objectives["rms_distance_m"][i] == pytest.approx(np.sqrt(np.mean(d ** 2)), rel=1e-9)


def test_plant_step_of_0_02_s_moves_the_objectives_little(setup):
    """The batch steps the plant at 0.02 s for speed; against 0.01 s (the SITL's step) the
    distance objective moves by under 3 % for the tuned set, by under 10 % for the paper's sets
    (limit cycles that wander 4-5 m: 4.29 against 4.70 m since the waves are averaged over the
    hull).  The heading objective is sensitive: gain changes of
    1e-6 move it by up to 7 % for the tuned set (bow-thruster dead band, bang-bang phases), and
    the step size moves it by 10 %; the paper's sets (limit cycles) by 5 %."""
    plant, model = setup
    sc = DpsScenario()
    res = run_dps_batch(plant, model, gains_array([load_controller(n).station.seed002 for n in NAMES]), sc)
    for i, name in enumerate(NAMES):
        tr = _pipeline_run(plant, model, name, sc, 0.01)
        d = np.hypot(tr.state[:, 0], tr.state[:, 1])
        h = np.degrees(np.abs(tr.state[:, 2]))
        rel = 0.03 if name == "mu_asv_tuned" else 0.10
        assert res.objectives["rms_distance_m"][i] == pytest.approx(np.sqrt(np.mean(d ** 2)), rel=rel), name
        rel = 0.15 if name == "mu_asv_tuned" else 0.06
        assert res.objectives["rms_heading_deg"][i] == pytest.approx(np.sqrt(np.mean(h ** 2)), rel=rel), name


def test_a_diverging_candidate_is_marked_dominated(setup):
    plant, model = setup
    g = gains_array([load_controller("mu_asv_tuned").station.seed002])
    g = {k: np.repeat(v, 2) for k, v in g.items()}
    g["k1"][1] = np.nan                     # a command that is not a number drives the plant to NaN
    with np.errstate(invalid="ignore"):
        res = run_dps_batch(plant, model, g, DpsScenario(duration_s=2.0))
    for k, v in res.objectives.items():
        assert v[1] == 1e6 and v[0] < 1e3, k
