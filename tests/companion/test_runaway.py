"""Runaway faults over MAVLink against the bundled SITL's autopilot (``companion run`` as typed,
in this process on simulated time): a vehicle file with the bow thruster
mounted the wrong way round turns every heading correction into a push the other way; the
monitor calls it a spin, stops commanding and the run ends with exit 4."""
import math

import numpy as np
import pytest
import yaml

from companion.config.controller import CONTROLLER_DIR
from companion.config.vehicle import VEHICLE_DIR
from tests.companion.acceptance import run_mission

pytestmark = pytest.mark.slow


def test_a_wrong_way_bow_thruster_spins_the_boat_and_is_stopped(tmp_path):
    data = yaml.safe_load((VEHICLE_DIR / "mu_asv.yaml").read_text())
    bow = next(a for a in data["actuators"] if a["name"] == "bow")
    bow["azimuth_deg"] = -bow["azimuth_deg"]        # the file says port where the thruster pushes starboard
    model = tmp_path / "mu_asv_bow_reversed.yaml"
    model.write_text(yaml.safe_dump(data))
    run = run_mission(tmp_path, plant="mu_asv", model=str(model), controller="mu_asv_station",
                      steps=[{"name": "turn", "duration_s": 60, "surge_m_s": 0.3, "heading_deg": 30}])
    assert run.returncode == 4, run.stderr
    assert "aborted: spinning: yaw rate" in run.stderr
    log = run.log
    t, r = log["t_s"], np.degrees(log["yaw_rate_rad_s"])
    state = log["safety"]
    stop_at = float(t[np.where(state == "active")[0][-1] + 1])     # the first tick not commanding
    fast = np.where(np.abs(r) > 60.0)[0]
    assert len(fast) and t[fast[0]] < stop_at, "the boat never spun"
    # the fault within the monitor's 1 s filter and 1 s hold of the first tick past 60 deg/s
    print(f"past 60 deg/s at {t[fast[0]]:.2f} s, stopped at {stop_at:.2f} s")
    assert stop_at - t[fast[0]] <= 3.0, (t[fast[0]], stop_at)
    # then neutral, then released: nothing more commanded
    assert set(state[t > stop_at]) <= {"neutral", "released"}
    pwm = np.column_stack([log[f"pwm_{n}"] for n in ("main_port", "main_starboard", "bow")])
    after = (t > stop_at) & (state == "neutral")
    assert np.all(np.abs(pwm[after].astype(float) - 1500.0) < 1e-6)
    assert stop_at < 30.0 and math.isfinite(stop_at)


BEAM_ON = [{"name": "hold", "duration_s": 150, "hold": "here", "heading_deg": 90}]


def _fixed_heading_station(tmp_path):
    """mu_asv_station without weathervaning: the step's heading is held whatever the weather."""
    data = yaml.safe_load((CONTROLLER_DIR / "mu_asv_station.yaml").read_text())
    data["station"]["weathervane_time_constant_s"] = 0.0
    path = tmp_path / "mu_asv_station_fixed_heading.yaml"
    path.write_text(yaml.safe_dump(data))
    return str(path)


def _drift(log):
    t = log["t_s"] - log["t_s"][0]
    d = np.hypot(log["north_m"] - log["sp_hold_north_m"].astype(float),
                 log["east_m"] - log["sp_hold_east_m"].astype(float))
    hdg = np.degrees(log["heading_rad"])
    return t, d, hdg


def test_beam_on_to_a_wind_it_cannot_hold_it_says_so_and_turns_into_the_wind(tmp_path):
    """Issue 10: held beam-on to 10 m/s, the mu_asv (its bow thruster the only lateral force) drifted
    34 m in 90 s and nothing said so.  On a fixed heading (weathervaning off): a WARNING within
    seconds of the drift passing 5 m, then (on_cannot_hold into_wind) the bow turns to the hold point
    and the boat holds."""
    run = run_mission(tmp_path, plant="mu_asv", model="mu_asv", controller=_fixed_heading_station(tmp_path),
                      steps=BEAM_ON, sitl_args=("--wind", "10,0"))
    assert run.returncode == 0, run.stderr
    assert "cannot hold: " in run.stderr and "m off the point with the actuators at their limit" in run.stderr
    log = run.log
    t, d, hdg = _drift(log)
    sp_hdg = np.degrees(log["sp_heading_rad"].astype(float))
    turned = np.where(np.abs(sp_hdg - 90.0) > 1.0)[0]
    assert len(turned), "the heading set-point never left 90 deg"
    t_turn = t[turned[0]]
    first_5m = t[np.argmax(d > 5.0)]
    print(f"5 m off at {first_5m:.1f} s, into the weather at {t_turn:.1f} s, worst {d.max():.1f} m, "
          f"last 30 s p95 {np.percentile(d[t > t[-1] - 30], 95):.2f} m")
    assert t_turn - first_5m <= 8.0          # cannot_hold_s (5 s) of growth, then the warning
    tail = t > t[-1] - 30.0
    assert np.percentile(np.abs((hdg[tail] + 180) % 360 - 180), 95) < 30.0   # bow to the wind (from 0 deg)
    assert d[-1] < d.max() and np.percentile(d[tail], 95) < 0.8 * d.max()    # no longer drifting away


def test_beam_on_with_weathervaning_it_turns_into_the_wind_by_itself(tmp_path):
    """The shipped mu_asv_station weathervanes: the drift makes the lateral loop ask for force, the
    bow turns into the wind before the drift reaches the monitor's 5 m, and the boat holds."""
    run = run_mission(tmp_path, plant="mu_asv", model="mu_asv", controller="mu_asv_station", steps=BEAM_ON,
                      sitl_args=("--wind", "10,0"))
    assert run.returncode == 0, run.stderr
    t, d, hdg = _drift(run.log)
    tail = t > t[-1] - 30.0
    print(f"worst {d.max():.1f} m, last 30 s p95 {np.percentile(d[tail], 95):.2f} m")
    assert d.max() < 7.0                                                      # measured 4.8 m
    assert np.percentile(np.abs((hdg[tail] + 180) % 360 - 180), 95) < 30.0   # bow to the wind (from 0 deg)
    assert np.percentile(d[tail], 95) < 1.0          # measured 0.33 m (weather law: 1.9 m)
