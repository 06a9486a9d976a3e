"""The demo's report rows from a companion.csv: which steps are judged as what."""
import csv
import math

import numpy as np

from smc_tools.demo import report

STEPS = [{"name": "speed step", "duration_s": 40, "surge_m_s": 1.0, "heading_deg": 0},
         {"name": "heading +30", "duration_s": 40, "surge_m_s": 1.0, "heading_deg": 30}]


def _log(path, start_heading_deg):
    """A boat that lies start_heading_deg off at the start, answers both steps first-order (3 s)."""
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["t_s", "step", "surge_m_s", "heading_rad"])
        for k in range(800):
            t = k * 0.1
            step, t0 = ("speed step", 0.0) if t < 40 else ("heading +30", 40.0)
            u = 1.0 - math.exp(-t / 3.0)
            h = start_heading_deg * math.exp(-t / 3.0) if t < 40 else 30.0 * (1 - math.exp(-(t - t0) / 3.0))
            w.writerow([f"{t:.2f}", step, f"{u:.5f}", f"{math.radians(h):.6f}"])
    return path


def test_a_start_a_few_degrees_off_is_no_heading_step_but_a_turn_is(tmp_path):
    rows = report(_log(tmp_path / "a.csv", 2.5), STEPS)
    assert [(r["step"], r["quantity"]) for r in rows] == [("speed step", "surge m/s"), ("heading +30", "heading deg")]
    heading = rows[1]
    assert heading["passed"] and heading["overshoot_pct"] == 0.0 and heading["steady_error_deg"] < 0.05
    rows = report(_log(tmp_path / "b.csv", -40.0), STEPS)     # lying 40 deg off: the first step turns it
    first = [r for r in rows if r["step"] == "speed step" and r["quantity"] == "heading deg"]
    assert len(first) == 1 and np.isfinite(first[0]["settling_time_s"])
