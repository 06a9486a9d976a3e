"""``companion compare``'s pieces that need no firmware: the mission, the refusals, the table."""
from __future__ import annotations

import argparse
import subprocess
import sys

import smc_tools.compare as compare


def test_mission_is_the_demos_with_a_slow_leg_before_station_keeping():
    steps = compare.mission_steps("mu_asv")
    assert [s["name"] for s in steps] == ["speed step", "heading +30", "heading 0", "slow", "station keeping"]
    assert steps[3] == {"name": "slow", "duration_s": 40, "surge_m_s": 0.5, "heading_deg": 0.0}
    assert compare.mission_steps("otter") == compare.DEMOS["otter"]["steps"]   # no hold: unchanged


def test_velocity_yaw_mask_ignores_position_acceleration_and_yaw_rate_only():
    m = compare.VELOCITY_YAW_MASK
    assert m & 0b111 == 0b111 and m & (0b111 << 3) == 0          # position ignored, velocity used
    assert m & (0b111 << 6) == 0b111 << 6                         # acceleration ignored
    assert m & (1 << 10) == 0 and m & (1 << 11)                   # yaw used, yaw rate ignored


def test_without_the_firmware_one_line_and_exit_3(monkeypatch, capsys):
    monkeypatch.setattr(compare, "ardupilot_dir", lambda: None)
    args = argparse.Namespace(vehicle="otter", sea="calm", out="unused", speedup=5.0, instance=24, json=False)
    assert compare.run_compare(args) == 3
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "the real ArduPilot SITL firmware is not here" in err[0]


def test_bad_choices_are_one_line_with_exit_2(tmp_path):
    for extra, message in ((["--vehicle", "motorboat"], "no built-in mission for motorboat; choose mu_asv, otter, "
                            "touristant"), (["--sea", "storm"], "--sea storm: choose calm, demo"),
                           (["--instance", "120"], "--instance 120: allowed 0 .. 99")):
        r = subprocess.run([sys.executable, "-m", "companion.cli", "compare", "--out", str(tmp_path), *extra],
                           capture_output=True, text=True, timeout=60)
        assert r.returncode == 2, (extra, r.stderr)
        assert message in r.stderr and "Traceback" not in r.stderr
        assert len(r.stderr.strip().splitlines()) == 1


def test_table_names_both_controllers_and_every_row(capsys):
    row = {"step": "speed step", "quantity": "surge m/s", "steady_error_pct": 1.8, "settling_time_s": 50.3,
           "overshoot_pct": 5.8}
    hold = {"step": "station keeping", "quantity": "hold", "p95_distance_m": 14.3, "p95_heading_err_deg": 167.1}
    smc_row = dict(row, steady_error_pct=0.09, settling_time_s=12.4, overshoot_pct=0.4)
    smc_hold = dict(hold, p95_distance_m=0.36, p95_heading_err_deg=2.2)
    results = {"ardupilot": {"rows": [row, hold], "chatter_us": {"speed step": 207, "station keeping": 336}},
               "companion": {"rows": [smc_row, smc_hold], "chatter_us": {"speed step": 1, "station keeping": 21},
                             "controller": "mu_asv_station"}}
    compare.print_table("mu_asv", "calm", results)
    out = capsys.readouterr().out
    assert "steady 1.8 %, settle 50.3 s, overshoot 5.8 %" in out and "steady 0.09 %, settle 12.4 s, overshoot 0.4 %" in out
    assert "p95 14.30 m, heading p95 167.1 deg" in out and "p95 0.36 m, heading p95 2.2 deg" in out
    assert "207 / 1 us" in out and "336 / 21 us" in out and "(mu_asv_station)" in out
