"""The companion (``companion run``, as a user types it) against the REAL ArduPilot firmware
flying the mu_asv through ``sitl bridge`` in the demo's sea: a speed step and station keeping,
judged by the demo's report on the companion's own log.  Instance -I 26 (24 is the compare
test's, and the suite's workers may run both at once).  3x real time: the companion runs on the
wall clock beside the firmware, so each 10 ms it is kept from the CPU is 10 ms times the speedup
of extra loop delay in the boat's time; at 5x with the suite's three workers busy the hold once read p95
0.88 m and 8.0 deg beside the other firmware tests (alone 0.21 m, 0.49 deg; beside two busy
loops 0.21 m at 5x and at 3x: the cause was not caught, so the loop's own figures are printed)."""
from __future__ import annotations

import json
import subprocess
import sys

import pytest
import yaml

from smc_tools.bridged_firmware import BridgedFirmware, ardupilot_dir
from smc_tools.demo import report
from tests.sitl.sitl_process import NO_WATCHDOG, gcs_env

pytestmark = [pytest.mark.integration, pytest.mark.firmware,
              pytest.mark.skipif(ardupilot_dir() is None, reason="the real ArduPilot SITL firmware is not here "
                                 "(../shared/ardupilot/run-sitl relative to the repository, or /work/shared/ardupilot)")]
SPEEDUP = 3.0
STEPS = [
    {"name": "speed step", "duration_s": 60, "surge_m_s": 1.0, "heading_deg": 0},
    # slowed first: arriving at 1 m/s the 13.6 s drive overshoots the point by ~6 m, past
    # cannot_hold_m (5 m), and mu_asv_station's on_cannot_hold into_wind then turns the held
    # heading to the point behind (a step to 0 m/s trips the overspeed monitor instead)
    {"name": "slow", "duration_s": 40, "surge_m_s": 0.5, "heading_deg": 0},
    {"name": "station keeping", "duration_s": 120, "hold": "here", "heading_deg": 0},
]


def test_companion_speed_step_and_station_keeping_on_the_real_firmware_through_the_bridge(tmp_path):
    mission = tmp_path / "mission.yaml"
    mission.write_text(yaml.safe_dump({"name": "through the bridge", "steps": STEPS}))
    with BridgedFirmware("mu_asv", 26, tmp_path, SPEEDUP, ["--wind", "5,0", "--waves", "0.2"],
                         env=gcs_env(tmp_path)) as bf:
        r = subprocess.run([sys.executable, "-m", "companion.cli", "run", "--connect", bf.url, "--vehicle", "mu_asv",
                            "--controller", "mu_asv_station", "--mission", str(mission), "--clock", "vehicle",
                            "--speedup", f"{SPEEDUP:g}", *NO_WATCHDOG, "--arm", "--set-override-timeout", "--log-level", "info", "--log",
                            str(tmp_path / "run")], capture_output=True, text=True, timeout=400, env=gcs_env(tmp_path))
        stats = bf.stop()
    assert r.returncode == 0 and '"stop": "mission complete"' in r.stdout, r.stderr[-3000:]
    assert "autopilot GCS sysid: MAV_GCS_SYSID = 255" in r.stderr
    assert stats["resets"] == 0 and stats["lost_frames"] == 0
    rows = {(row["step"], row["quantity"]): row for row in report(tmp_path / "run" / "latest" / "companion.csv",
                                                                  STEPS, ["main_port", "main_starboard", "bow"])}
    speed, hold = rows[("speed step", "surge m/s")], rows[("station keeping", "hold")]
    loop = json.loads(r.stdout.strip().splitlines()[-1])   # the companion's own: overruns, jitter, tick
    print(f"through the bridge: speed {speed}, hold {hold}, bridge {stats}, companion loop "
          f"{ {k: loop.get(k) for k in ('ticks', 'overruns', 'period_jitter_us', 'tick_us')} }")
    # the demo's targets (issue 10); measured: steady 0.15 %, settle 13.5 s, overshoot 1.5 %
    assert speed["steady_error_pct"] <= 2.0 and speed["overshoot_pct"] <= 10.0 and speed["settling_time_s"] <= 30.0
    # measured p95 0.46 m, 1.4 deg, 44 us: the demo's 0.5 m is met, but with less room than on the
    # bundled SITL (0.29 m): here the loop runs at 40 Hz (the firmware denies ATTITUDE at 50 Hz) on
    # the EKF's estimates, and the pace is wall-clock (3x), so the bound on distance is 0.75 m
    assert hold["p95_distance_m"] <= 0.75 and hold["p95_heading_err_deg"] <= 3.0 and hold["mains_pwm_std_us"] <= 60.0
