"""The rudder motorboat from nothing against the REAL ArduPilot Rover firmware
(``../shared/ardupilot``, ``--model motorboat``): ``companion init -> steptest -> identify ->
run`` as a user types them, no hand-written number in the vehicle file.

Skipped with the reason when that folder is absent (a user's fresh clone).  Instances -I 10 (the
step test), then 11, 13, 40 and 41 (TCP 5870, 5890, 6160, 6170: the four runs on the identified
file and its deliberately wrong copies, each on its own fresh boot, at the same time), each started
in a temporary working folder and stopped by its PID; 5x real time (8x aborted once mid-sweep
under the full suite).
"""
from __future__ import annotations

import subprocess
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest
import yaml

from companion.config.identified import load_identified
from companion.plot import read_log
from tests.companion.roundtrip import CLI, MISSION, identify_by_steps, run_steps
from tests.companion.runtime.test_real_firmware import ARDUPILOT, Firmware
from tests.sitl.sitl_process import NO_WATCHDOG, gcs_env

pytestmark = [pytest.mark.integration, pytest.mark.firmware,
              pytest.mark.skipif(ARDUPILOT is None, reason="the real ArduPilot SITL firmware is not here "
                                 "(../shared/ardupilot/run-sitl relative to the repository, or /work/shared/ardupilot)")]
# 5x.  8x once aborted mid-sweep under the full suite: the overrun watchdog, then at its default
# 3 periods x 8 (75 ms of wall time), since widened by NO_WATCHDOG.  10x halves this test (~72 s)
# with the same figures (four runs, three beside a CPU hog: surge 0.0-0.97 % steady, 0.0-3.0 %
# overshoot, heading 0.13-0.18 deg, <= 0.1 %), but the loop's attitude-stale limit, 0.5 s of
# vehicle time, is then 50 ms of wall time: full suites beside another job (on 3 workers and on 4)
# aborted the step test ("attitude stale (0.7 s old)"; another 3-worker one read 0.33 s)
SPEEDUP = 5.0
HOME_NORTH = "-35.363261,149.165230,584,0"   # run-sitl's home, pointing north: the 30 deg step is to 30 deg


def Rover(tmp_path: Path, instance: int) -> Firmware:
    """``run-sitl rover --model motorboat -I N``, home pointing north; it boots once the companion connects."""
    return Firmware(tmp_path, instance, SPEEDUP, extra=("--model", "motorboat", "--home", HOME_NORTH))


def test_real_motorboat_init_steptest_identify_then_run_meets_the_issue_targets(tmp_path):
    env = gcs_env(tmp_path)
    with Rover(tmp_path, instance=10) as fw:
        ident, summary = identify_by_steps(fw.url, tmp_path, SPEEDUP, env)
    print(summary["table"], {k: summary[k] for k in ("sweep", "surge_gains", "cruise_gain")})
    skeleton = yaml.safe_load((tmp_path / "boat.yaml").read_text())
    assert skeleton["layout"] == "rudder_throttle"
    assert [(a["name"], a["servo_function"], a["servo_channel"]) for a in skeleton["actuators"]] == [
        ("rudder", 26, 1), ("throttle", 70, 3)]
    v = load_identified(ident)
    # the sweep found 2 m/s near 1520 us (README: ~1520 us holds 2 m/s), not at the old 1566 us
    assert 1512 <= 1500 + 400 * summary["cruise_gain"] <= 1528
    e = [p.e_per_gain for p in v.surge.e_curve]
    assert len(e) == 3 and e[0] > e[1] > e[2]
    assert v.yaw.by == "rudder" and 0.05 <= v.yaw.tau_positive_s <= 0.3   # the rudder answers in ~0.1 s
    # the four runs are independent (each its own fresh boot pointing north, its own folder): run
    # at once they take the time of one (~25 s of wall time each instead of ~100 s in a row)
    with ThreadPoolExecutor(max_workers=4) as pool:
        identified = pool.submit(_run_on_fresh_boot, tmp_path, 11, ident, tmp_path, env)
        wrong = {k: pool.submit(_run_on_fresh_boot, tmp_path, instance, _edited(ident, tmp_path / f"e_x{k:g}.yaml",
                                                                                  _scale_e(k)),
                                _folder(tmp_path / f"e_x{k:g}"), env)
                 for k, instance in ((0.5, 13), (2.0, 40))}
        flipped = pool.submit(_flipped_rudder_run, tmp_path, 41, ident, env)
        rows = identified.result()
        rows_wrong = {k: f.result() for k, f in wrong.items()}
        flipped_stderr = flipped.result()
    print(rows)
    speed, heading = rows["surge m/s"], rows["heading deg"]
    assert speed["steady_error_pct"] <= 3.0 and speed["overshoot_pct"] <= 10.0, speed
    assert heading["steady_error_deg"] <= 2.0 and heading["overshoot_pct"] <= 10.0, heading
    # the identified file made wrong on purpose: E half and double what was measured still meets
    # the targets (the law feeds no measurement back through 1/E; bundled motorboat: 0.13 % / 3.4 %
    # and 2.04 % / 2.8 %), and a rudder pattern of the wrong sign (the init file's CHECK a user can
    # miss) turns every correction the wrong way: the companion stops commanding and exits 4
    # instead of circling
    for k, rows in rows_wrong.items():
        print(f"E x {k:g}:", rows)
        speed, heading = rows["surge m/s"], rows["heading deg"]
        assert speed["steady_error_pct"] <= 3.0 and speed["overshoot_pct"] <= 10.0, (k, speed)
        assert heading["steady_error_deg"] <= 2.0 and heading["overshoot_pct"] <= 10.0, (k, heading)
    print(flipped_stderr[-800:])
    assert "companion: aborted: " in flipped_stderr and ("cannot hold" in flipped_stderr or "spinning" in flipped_stderr)
    log = read_log(tmp_path / "flipped" / "run" / "latest" / "companion.csv")
    active = log["t_s"][log["safety"] == "active"]
    assert active[-1] - active[0] <= 30.0   # stopped within the first step, not after circling through the mission


def _folder(path: Path) -> Path:
    path.mkdir()
    return path


def _run_on_fresh_boot(tmp_path: Path, instance: int, vehicle: Path, folder: Path, env) -> dict[str, dict]:
    """The round trip's mission on ``vehicle`` (a fresh boot pointing north on ``instance``): each step's row."""
    with Rover(tmp_path, instance) as fw:
        return run_steps(fw.url, vehicle, "motorboat_identified", folder, SPEEDUP, env)


def _edited(ident: Path, out: Path, edit) -> Path:
    doc = yaml.safe_load(ident.read_text())
    edit(doc)
    out.write_text(yaml.safe_dump(doc))
    return out


def _scale_e(k: float):
    def edit(doc):
        for p in doc["surge"]["e_curve"]:
            p["e_per_gain"] *= k
        for axis in ("surge", "yaw"):
            for key in ("e_positive_per_gain", "e_negative_per_gain"):
                doc[axis][key] *= k
    return edit


def _flip_rudder(doc):
    for p in doc["yaw"]["pattern"]:
        p["weight"] = -p["weight"]


def _flipped_rudder_run(tmp_path: Path, instance: int, ident: Path, env) -> str:
    """The identified file with its rudder pattern's sign flipped, on a fresh boot: must exit 4
    (aborted); its stderr."""
    flipped = _edited(ident, tmp_path / "rudder_flipped.yaml", _flip_rudder)
    mission = _folder(tmp_path / "flipped") / "mission.yaml"
    mission.write_text(MISSION.format(u=2.0, d=30.0))
    with Rover(tmp_path, instance) as fw:
        r = subprocess.run([*CLI, "run", "--connect", fw.url, "--vehicle", str(flipped), "--controller",
                            "motorboat_identified", "--mission", str(mission), "--log", str(tmp_path / "flipped" / "run"),
                            "--clock", "vehicle", "--speedup", f"{SPEEDUP:g}", *NO_WATCHDOG, "--arm", "--set-override-timeout"],
                           capture_output=True, text=True, timeout=120, env=env)
    assert r.returncode == 4, r.stderr[-2000:]
    return r.stderr
