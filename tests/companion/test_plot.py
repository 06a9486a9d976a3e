"""Plots say what they show: title with vehicle and sea, faults and step boundaries marked."""
import json

import numpy as np

from companion.plot import _spans, _step_starts, held_heading_rad, plot_log, run_title, sea_from_sitl_args


def test_fault_spans_and_step_starts():
    t = np.arange(6.0)
    assert _spans(t, np.array([0, 1, 1, 0, 1, 1], bool)) == [(1.0, 3.0), (4.0, 5.0)]
    assert _step_starts(t, np.array(["a", "a", "b", "b", "", "c"], object)) == [(0.0, "a"), (2.0, "b"), (5.0, "c")]


def test_title_names_vehicle_and_sea(tmp_path):
    assert sea_from_sitl_args(["--wind", "10,0", "--waves", "0.3"]) == "wind 10 m/s from 0 deg, waves Hs 0.3 m"
    assert sea_from_sitl_args([]) == "calm water"
    (tmp_path / "run.json").write_text(json.dumps({"vehicle": "mu_asv", "controller": "mu_asv_station",
                                                   "mission": "hold", "sea": "10 m/s wind"}))
    assert run_title(tmp_path / "companion.csv") == "mu_asv, mu_asv_station, hold, sea: 10 m/s wind"
    assert run_title(tmp_path / "companion.csv", "given") == "given"


def test_plot_with_faults_steps_and_twin_thrusters(tmp_path):
    cols = ["t_s", "step", "safety", "north_m", "east_m", "heading_rad", "surge_m_s", "sp_surge_m_s",
            "sp_heading_rad", "roll_rate_rad_s", "sp_hold_north_m", "sp_hold_east_m", "pwm_main_port",
            "pwm_main_starboard"]
    rows = [",".join(cols)]
    for i in range(200):
        state = "neutral" if 80 <= i < 120 else "active"
        rows.append(f"{i * 0.02},{'one' if i < 100 else 'two'},{state},{i * 0.01},0,0,1,1,0,0,,,1600,1600")
    (tmp_path / "companion.csv").write_text("\n".join(rows) + "\n")
    pngs = plot_log(tmp_path / "companion.csv", tmp_path / "png", title="otter, calm water")
    assert [p.name for p in pngs] == ["response.png", "track.png"] and all(p.stat().st_size > 10_000 for p in pngs)


def test_a_row_cut_short_by_a_kill_is_left_out(tmp_path):
    from companion.plot import read_log
    (tmp_path / "companion.csv").write_text("t_s,step,north_m\n0,a,1\n0.02,a,2\n0.04,a")   # SIGKILL mid-row
    c = read_log(tmp_path / "companion.csv")
    assert list(c["t_s"]) == [0.0, 0.02] and list(c["north_m"]) == [1.0, 2.0]


def test_the_held_heading_is_the_loops_set_point_and_the_missions_where_the_log_has_none():
    """A station keeper's weathervane turns the heading its loops hold off the mission's: the demo
    judges and plots that one (``heading_sp``), the mission's where a tick logged none."""
    c = {"sp_heading_rad": np.array([0.0, 0.0, 0.0]), "heading_sp": np.array([0.02, np.nan, -0.05])}
    assert held_heading_rad(c).tolist() == [0.02, 0.0, -0.05]
    assert held_heading_rad({"sp_heading_rad": np.array([0.1])}).tolist() == [0.1]
