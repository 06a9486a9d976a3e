"""``init -> steptest -> identify -> run`` as a user types it, against any autopilot: the
helper the bundled-SITL and the real-firmware round trips share.  Nothing hand-written reaches
the run: the vehicle file is what init wrote and identify filled in."""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

from smc_tools.demo import report
from tests.sitl.sitl_process import NO_WATCHDOG

CLI = [sys.executable, "-m", "companion.cli"]
# a 0 -> 2 m/s speed step, then a 30 deg heading step at that speed (the autopilot starts
# pointing north: both round trips boot it with home heading 0)
MISSION = ("name: round trip\nsteps:\n"
           "  - {{name: surge step, duration_s: {d}, surge_m_s: {u}, heading_deg: here}}\n"
           "  - {{name: heading +30, duration_s: {d}, surge_m_s: {u}, heading_deg: 30}}\n")


def _steps(speed_m_s: float) -> list[dict]:
    return [{"name": "surge step", "surge_m_s": speed_m_s, "heading_deg": "here"},
            {"name": "heading +30", "surge_m_s": speed_m_s, "heading_deg": 30}]


def _ahead_of_the_tests() -> None:
    """The companion a little ahead of the test workers for the CPU, as on a boat computer where
    nothing else competes with it (where allowed: root, or CAP_SYS_NICE).  Under --clock vehicle a
    100 ms stall at 5x is 0.5 s of the firmware's time without attitude, which the companion
    rightly stops on ("attitude stale"): the CI's 3 workers on 2 cores caused that once."""
    try:
        os.nice(-5)
    except OSError:
        pass


def process_cli(env=None):
    """``companion ARGS`` as its own process (the real devices, the wall or vehicle clock)."""
    def cli(args: list[str], timeout_s: float) -> str:
        r = subprocess.run(CLI + args, capture_output=True, text=True, timeout=timeout_s, env=env,
                           preexec_fn=_ahead_of_the_tests)
        assert r.returncode == 0, f"companion {args[0]} exited {r.returncode}: {r.stderr[-3000:]}"
        return r.stdout
    return cli


def in_process_cli(world):
    """``companion ARGS`` in this process against a ``sim_world.SimAutopilot`` (simulated time)."""
    def cli(args: list[str], timeout_s: float) -> str:
        rc, out, err = world.cli(*args)
        assert rc == 0, f"companion {args[0]} exited {rc}: {err[-3000:]}"
        return out
    return cli


def identify_by_steps(url: str, tmp_path: Path, speedup: float, env=None, steptest_args=(),
                      cli=None, name: str = "boat", before_steptest=None) -> tuple[Path, dict]:
    """init, steptest, identify against the autopilot at ``url``: the identified file and the
    step test's summary (the sweep, the gains it chose).  ``before_steptest``: called between
    init and steptest (the sub's test waits there for its EKF)."""
    cli = cli or process_cli(env)
    init = tmp_path / f"{name}.yaml"
    assert "layout" in cli(["init", "--connect", url, "--out", str(init), "--name", name], 60)
    if before_steptest is not None:
        before_steptest()
    out = cli(["steptest", "--connect", url, "--vehicle", str(init), "--log", str(tmp_path / "steptest"),
               "--clock", "vehicle", "--speedup", f"{speedup:g}", *NO_WATCHDOG, "--arm", "--set-override-timeout",
               "--log-level", "info", *steptest_args], 300)
    summary = json.loads(out.strip().splitlines()[-1])
    ident = tmp_path / f"{name}_identified.yaml"
    summary["table"] = cli(["identify", str(tmp_path / "steptest"), "--vehicle", str(init), "--out", str(ident)], 60)
    return ident, summary


def run_steps(url: str, ident: Path, controller: str, tmp_path: Path, speedup: float, env=None,
              speed_m_s: float = 2.0, step_s: float = 30.0, cli=None) -> dict[str, dict]:
    """The mission on the identified file; each step's row of the demo's report, by quantity."""
    cli = cli or process_cli(env)
    mission = tmp_path / "mission.yaml"
    mission.write_text(MISSION.format(u=speed_m_s, d=step_s))
    cli(["run", "--connect", url, "--vehicle", str(ident), "--controller", controller, "--mission", str(mission),
         "--log", str(tmp_path / "run"), "--clock", "vehicle", "--speedup", f"{speedup:g}", *NO_WATCHDOG, "--arm",
         "--set-override-timeout"], 120 + 2 * step_s)
    rows = report(tmp_path / "run" / "latest" / "companion.csv", _steps(speed_m_s))
    return {r["quantity"]: r for r in rows}
