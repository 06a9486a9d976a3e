"""``companion compare`` end to end on the REAL firmware (``../shared/ardupilot``) flying the otter
through ``sitl bridge`` in calm water: ArduPilot's GUIDED flies the steps, the companion flies
them, and the table's numbers are the ones each run produced.  Instance -I 24, 5x (~80 s)."""
from __future__ import annotations

import json
import subprocess
import sys

import pytest

from smc_tools.bridged_firmware import ardupilot_dir
from smc_tools.demo import TARGETS
from tests.sitl.sitl_process import gcs_env

pytestmark = [pytest.mark.integration, pytest.mark.firmware,
              pytest.mark.skipif(ardupilot_dir() is None, reason="the real ArduPilot SITL firmware is not here "
                                 "(../shared/ardupilot/run-sitl relative to the repository, or /work/shared/ardupilot)")]


def test_compare_otter_calm_both_controllers_fly_every_step(tmp_path):
    r = subprocess.run([sys.executable, "-m", "companion.cli", "compare", "--vehicle", "otter", "--sea", "calm",
                        "--json", "--instance", "24", "--speedup", "5", "--out", str(tmp_path)],
                       capture_output=True, text=True, timeout=600, env=gcs_env(tmp_path))
    assert r.returncode == 0, r.stderr[-3000:]
    res = json.loads(r.stdout.strip().splitlines()[-1])
    assert res == json.loads((tmp_path / "compare.json").read_text())
    assert (tmp_path / "response.png").stat().st_size > 10_000 and (tmp_path / "track.png").stat().st_size > 10_000
    for side in ("ardupilot", "companion"):
        b = res[side]["bridge"]
        assert b["resets"] == 0 and b["lost_frames"] == 0 and b["bad_datagrams"] == 0
        assert b["speedup"] >= 4.0   # asked 5x: the lockstep kept up
    ap = {(x["step"], x["quantity"]): x for x in res["ardupilot"]["rows"]}
    smc = {(x["step"], x["quantity"]): x for x in res["companion"]["rows"]}
    steps = [("speed step", "surge m/s"), ("heading +30", "heading deg"), ("heading 0", "heading deg")]
    assert all(k in ap and k in smc for k in steps), (ap.keys(), smc.keys())
    # ArduPilot's GUIDED really flew the steps: speed and heading reached (measured 0.01 %, 0.03 deg)
    assert ap[steps[0]]["steady_error_pct"] <= 2.0
    assert ap[steps[1]]["steady_error_deg"] <= 1.0 and ap[steps[2]]["steady_error_deg"] <= 1.0
    # the companion meets the demo's targets in calm water (measured 0.2 % / 8.7 s, 0 % / 4.2 s)
    for key in steps:
        row = smc[key]
        for metric, limit in TARGETS[key[1]].items():
            assert row[metric] is not None and row[metric] <= limit, (key, metric, row)
