"""Issue acceptance: ``companion run`` as typed drives the SITL's autopilot over MAVLink (in this
process on simulated time, the truth the plant's state; over a serial pseudo-terminal and UDP as
two processes, the truth from a second connection).  Numbers are the issue's."""
import math

import numpy as np
import pytest
import yaml

from companion.config.vehicle import VEHICLE_DIR
from companion.metrics import step_metrics
from tests.companion.acceptance import run_mission

pytestmark = pytest.mark.slow
VEH = str(VEHICLE_DIR)


def test_touristant_surge_step_and_heading_step(tmp_path):
    run = run_mission(tmp_path, plant="touristant", model=f"{VEH}/touristant.yaml",
                      controller="touristant_surge_heading",
                      steps=[{"name": "surge", "duration_s": 60, "surge_m_s": 2.0, "heading_deg": 0},
                             {"name": "turn", "duration_s": 60, "surge_m_s": 2.0, "heading_deg": 90}])
    assert run.returncode == 0, run.stderr
    t, u = run.truth_in("surge", "surge")
    m = step_metrics(t, u, 0.0, 2.0)
    print("touristant surge step:", m)
    assert m.steady_error_pct <= 1.0, m
    assert m.overshoot_pct <= 2.0, m
    t, h = run.truth_in("turn", "heading")
    hdg = np.degrees(h)
    m = step_metrics(t, hdg, 0.0, 90.0, band_abs=2.0)
    print("touristant heading step:", m)
    assert m.settling_time_s < 40.0, m  # settles within 2 degrees and stays there
    assert abs(np.mean(hdg[t > 45]) - 90.0) < 2.0


def test_auv_surge_while_roll_rate_is_held(tmp_path):
    run = run_mission(tmp_path, plant="auv_2dof", model=f"{VEH}/auv_2dof.yaml", controller="auv_surge_roll",
                      steps=[{"name": "run", "duration_s": 60, "surge_m_s": 1.5, "roll_rate_deg_s": 10}])
    assert run.returncode == 0, run.stderr
    t, u = run.truth_in("run", "surge")
    m = step_metrics(t, u, 0.0, 1.5)
    print("auv surge:", m)
    assert m.steady_error_pct <= 1.0, m       # seed 000's claim
    a, b = run.step_window("run")
    sel = (run.roll_rate[:, 0] > a + 30) & (run.roll_rate[:, 0] < b)
    assert np.degrees(np.mean(run.roll_rate[sel, 1])) == pytest.approx(10.0, abs=0.5)


def _hold(run, skip_s=30.0):
    """Distance from the hold point, the heading error against the heading the companion holds
    (its weathervane turns it: the log's ``heading_sp``) and that held heading, each after ``skip_s``."""
    t, n = run.truth_in("hold", "north", skip_s)
    _, e = run.truth_in("hold", "east", skip_s)
    _, h = run.truth_in("hold", "heading", skip_s)
    a, _ = run.step_window("hold")
    i0 = np.searchsorted(run.truth["t"], a)
    point = (run.truth["north"][i0], run.truth["east"][i0])
    d = np.hypot(n - point[0], e - point[1])
    in_hold = run.log["step"] == "hold"
    held = np.interp(t + a, run.log["t_s"][in_hold], np.unwrap(run.log["heading_sp"][in_hold].astype(float)))
    herr = np.degrees(np.abs((h - held + math.pi) % (2 * math.pi) - math.pi))
    return d, herr, np.degrees((held + math.pi) % (2 * math.pi) - math.pi)


STATION = [{"name": "hold", "duration_s": 150, "hold": "here", "heading_deg": 0}]
SEA = ("--wind", "10,0", "--waves", "0.3")


def _station_keeping(tmp_path, plant: str, label: str, metres: float, degrees: float) -> None:
    """Hold station 150 s in the SEA; 95 % of the samples after 30 s within ``metres`` and ``degrees``."""
    run = run_mission(tmp_path, plant=plant, model=f"{VEH}/mu_asv.yaml", controller="mu_asv_station",
                      steps=STATION, sitl_args=SEA)
    assert run.returncode == 0, run.stderr
    d, herr, held_deg = _hold(run)
    print(f"{label}: within {metres:g} m", np.mean(d <= metres), "p95 m", np.percentile(d, 95),
          f"within {degrees:g} deg", np.mean(herr <= degrees), "p95 deg", np.percentile(herr, 95),
          "held heading", held_deg.min(), "..", held_deg.max())
    assert np.mean(d <= metres) >= 0.95, np.percentile(d, 95)
    assert np.mean(herr <= degrees) >= 0.95, np.percentile(herr, 95)
    assert np.max(np.abs(held_deg)) <= 15.0, held_deg   # the bow stays to the weather (wind from 0 deg)


def test_mu_asv_station_keeping_in_wind_and_waves(tmp_path):
    _station_keeping(tmp_path, "mu_asv", "station keeping", 1.0, 5.0)


def test_mu_asv_station_keeping_with_model_mismatch(tmp_path):
    """The plant is 20 % heavier with 30 % less drag than the companion's vehicle file."""
    data = yaml.safe_load((VEHICLE_DIR / "mu_asv.yaml").read_text())
    data["rigid_body"]["mass_kg"] *= 1.2
    for k in ("x_abs_u_u_kg_m", "y_v_kg_s", "y_abs_v_v_kg_m", "n_r_kg_m2_s", "n_abs_r_r_kg_m2"):
        data["damping"][k] *= 0.7
    plant = tmp_path / "mu_asv_heavy.yaml"
    plant.write_text(yaml.safe_dump(data))
    _station_keeping(tmp_path, str(plant), "mismatch", 2.0, 10.0)


def test_identified_first_order_boat_tracks_a_speed_step(tmp_path):
    run = run_mission(tmp_path, plant="mu_asv", model=f"{VEH}/mu_asv_identified.yaml",
                      controller="identified_surge_heading",
                      steps=[{"name": "run", "duration_s": 90, "surge_m_s": 0.6, "heading_deg": 0}])
    assert run.returncode == 0, run.stderr
    t, u = run.truth_in("run", "surge")
    tail = t > 60
    print("identified speed step: mean", np.mean(u[tail]))
    assert abs(np.mean(u[tail]) / 0.6 - 1.0) <= 0.03, np.mean(u[tail])


@pytest.mark.integration
@pytest.mark.parametrize("connect", ["serial", "udp"])
def test_drives_over_serial_pty_and_udp(tmp_path, connect):
    run = run_mission(tmp_path, plant="touristant", model=f"{VEH}/touristant.yaml",
                      controller="touristant_surge_heading", connect=connect,
                      steps=[{"name": "surge", "duration_s": 60, "surge_m_s": 2.0, "heading_deg": 0}])
    assert run.returncode == 0, run.stderr
    t, u = run.truth_in("surge", "surge")
    print(connect, "surge mean", np.mean(u[t > 45]))
    assert abs(np.mean(u[t > 45]) / 2.0 - 1.0) <= 0.01


def test_tuned_seed002_dps_runs_on_the_identified_boat_and_beats_ga1(tmp_path):
    """The set `sitl tune` wrote, run by `companion run` on the identified first-order vehicle
    file against the SITL, next to the paper's GA1: seed 002's simple DPS (no lateral control,
    so the boat drifts a little across the wind) holds it near the point, bow to the wind."""
    p95 = {}
    for name in ("mu_asv_tuned", "mu_asv_ga1"):
        (tmp_path / name).mkdir()
        run = run_mission(tmp_path / name, plant="mu_asv", model=f"{VEH}/mu_asv_identified.yaml", controller=name,
                          steps=[{"name": "hold", "duration_s": 120, "hold": "here", "heading_deg": 0}],
                          sitl_args=SEA)
        assert run.returncode == 0, run.stderr
        d, herr, _ = _hold(run)
        p95[name] = (np.percentile(d, 95), np.percentile(herr, 95))
    print("seed 002 DPS p95 (m, deg):", p95)
    tuned, ga1 = p95["mu_asv_tuned"], p95["mu_asv_ga1"]
    assert tuned[0] <= 3.5 and tuned[1] <= 10.0           # measured 2.2-2.6 m, 4.6-6.1 deg
    assert tuned[0] < ga1[0] and tuned[1] < ga1[1]
