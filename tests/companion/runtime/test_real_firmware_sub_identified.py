"""ArduSub from nothing against the REAL firmware (``../shared/ardupilot``, ``--model vectored``):
``companion init -> steptest -> identify -> run`` as a user types them, no hand-written number
in the vehicle file.  The step test now covers the roll axis (issue 11 item 3); the run is
``identified_surge_roll`` on the identified file, then on that file with the roll E halved and
doubled (item 4: a law that cannot run away when E is wrong by a factor of two).

Instance -I 14 (TCP 5900), 5x real time, one boot for the four commands (the firmware part
takes ~2 min of wall time; 10x takes ~70 s with the same figures, but leaves the attitude-stale
limit 50 ms of wall time: see test_real_firmware_round_trip's SPEEDUP); skipped with the reason
when the firmware is absent."""
from __future__ import annotations

import subprocess
from pathlib import Path

import numpy as np
import pytest
import yaml

from companion.config.identified import load_identified
from companion.plot import read_log
from tests.companion.roundtrip import CLI, identify_by_steps
from tests.companion.runtime.test_real_firmware import ARDUPILOT
from tests.companion.runtime.test_real_firmware_sub import _second_half_mean, _wait_ekf_uses_gps, vectored_sub
from tests.sitl.sitl_process import NO_WATCHDOG, gcs_env

pytestmark = [pytest.mark.integration, pytest.mark.firmware,
              pytest.mark.skipif(ARDUPILOT is None, reason="the real ArduPilot SITL firmware is not here "
                                 "(../shared/ardupilot/run-sitl relative to the repository, or /work/shared/ardupilot)")]
INSTANCE, SPEEDUP = 14, 5.0


def _scaled_roll_e(ident: Path, k: float, out: Path) -> Path:
    doc = yaml.safe_load(ident.read_text())
    for key in ("e_positive_per_gain", "e_negative_per_gain"):
        doc["roll"][key] *= k
    out.write_text(yaml.safe_dump(doc, sort_keys=False))
    return out


def _run(url: str, vehicle: Path, log: Path, env) -> dict[str, float]:
    """``default_surge-roll`` on ``vehicle``: the second-half means the issue judges."""
    r = subprocess.run(CLI + ["run", "--connect", url, "--vehicle", str(vehicle), "--controller",
                              "identified_surge_roll", "--log", str(log), "--clock", "vehicle", "--speedup",
                              f"{SPEEDUP:g}", *NO_WATCHDOG, "--arm", "--set-override-timeout"],
                       capture_output=True, text=True, timeout=180, env=env)
    assert r.returncode == 0, r.stderr[-3000:]
    c = read_log(log / "latest" / "companion.csv")
    return {"surge": _second_half_mean(c, "surge step", "surge_m_s"),
            "roll": float(np.degrees(_second_half_mean(c, "roll 10 deg/s", "roll_rate_rad_s"))),
            "stopped": float(np.degrees(_second_half_mean(c, "roll stop", "roll_rate_rad_s")))}


def test_ardusub_init_steptest_identify_then_surge_roll_on_the_identified_file(tmp_path):
    env = gcs_env(tmp_path)
    with vectored_sub(tmp_path, INSTANCE, SPEEDUP) as fw:
        ident, summary = identify_by_steps(fw.url, tmp_path, SPEEDUP, env, name="sub",
                                           before_steptest=lambda: _wait_ekf_uses_gps(serial1=fw.serial1))
        print(summary["table"], {k: summary[k] for k in ("sweep", "surge_gains", "cruise_gain")})
        v = load_identified(ident)
        runs = {1.0: _run(fw.url, ident, tmp_path / "run", env)}
        for k in (0.5, 2.0):
            runs[k] = _run(fw.url, _scaled_roll_e(ident, k, tmp_path / f"roll_e_x{k:g}.yaml"),
                           tmp_path / f"run_x{k:g}", env)
    skeleton = yaml.safe_load((tmp_path / "sub.yaml").read_text())
    assert skeleton["layout"] == "vectored" and "roll" in skeleton and "e_positive_per_gain" not in skeleton["roll"]
    # identified from the steps alone: a roll axis both ways, from the steps that kept rolling
    assert v.roll is not None and v.roll.e_positive_per_gain > 0 and v.roll.e_negative_per_gain > 0
    assert {s.gain for s in v.roll.steps if s.used} == {0.7, 1.0}
    print({k: {q: round(x, 4) for q, x in r.items()} for k, r in runs.items()})
    for k, r in runs.items():   # issue 11: surge 0.5 m/s within 3 %, roll rate 10 deg/s within 10 %, and it stops
        assert abs(r["surge"] - 0.5) <= 0.03 * 0.5, (k, r)
        assert abs(r["roll"] - 10.0) <= 1.0, (k, r)
        assert abs(r["stopped"]) <= 1.0, (k, r)
