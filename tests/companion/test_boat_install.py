"""The boat's install: ``pip install .`` brings the runtime dependencies only (pymavlink, pyserial,
numpy, scipy, pyyaml); the simulator's tools are the ``sim`` extra, the test and ground-station
tools ``dev``.  The companion must import none of them, nor the simulator itself."""
from __future__ import annotations

import ast
import json
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from companion.plot import read_log
from tests.sitl.sitl_process import NO_WATCHDOG, SitlProcess

ROOT = Path(__file__).resolve().parents[2]
# not on the boat: the simulator and its tools, the development and ground-station tools
NOT_ON_THE_BOAT = ("sitl", "smc_tools", "tests", "pymoo", "tqdm", "distributed", "dask", "mavsdk", "hypothesis",
                   "pytest", "MAVProxy")
# optional on the boat, imported only by the command that needs it (and said so when missing)
LAZY = {"matplotlib": {"companion/plot.py", "companion/cli.py"}, "pygame": {"companion/runtime/joystick.py"}}


def _imports(path: Path):
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            yield from (a.name.split(".")[0] for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            yield node.module.split(".")[0]


def test_the_companion_imports_nothing_the_boat_does_not_install():
    runtime = {r.split(">")[0].split("=")[0].split("[")[0].lower()
               for r in tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["dependencies"]}
    assert runtime == {"pymavlink", "pyserial", "numpy", "scipy", "pyyaml"}
    found = {}
    for path in sorted((ROOT / "companion").rglob("*.py")):
        rel = str(path.relative_to(ROOT))
        for name in _imports(path):
            if name in NOT_ON_THE_BOAT or (name in LAZY and rel not in LAZY[name]):
                found.setdefault(rel, set()).add(name)
    assert not found, found


# the companion's process with every module the boat lacks made unimportable
BLOCKED_RUN = """
import sys
BLOCKED = set(sys.argv[1].split(","))
class NotOnTheBoat:
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in BLOCKED:
            raise ModuleNotFoundError(f"No module named {name!r} (not on the boat)", name=name)
        return None
sys.meta_path.insert(0, NotOnTheBoat())
from companion.cli import main
sys.exit(main(sys.argv[2:]))
"""


@pytest.mark.integration
def test_the_companion_runs_a_mission_with_only_the_boats_install(tmp_path):
    blocked = ",".join((*NOT_ON_THE_BOAT, *LAZY))
    with SitlProcess(vehicle="otter", speedup=5.0, endpoints=("tcpin:127.0.0.1:0",)) as sitl:
        r = subprocess.run([sys.executable, "-c", BLOCKED_RUN, blocked, "run", "--connect",
                            f"tcp:127.0.0.1:{sitl.tcp_port}", "--vehicle", "otter", "--controller",
                            "otter_surge_heading", "--duration", "20", "--clock", "vehicle", "--speedup", "5",
                            "--arm", "--set-override-timeout", *NO_WATCHDOG, "--log",
                            str(tmp_path / "log")], capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout.strip().splitlines()[-1])["stop"] == "duration reached"
    log = read_log(tmp_path / "log" / "latest" / "companion.csv")
    active = log["safety"] == "active"
    assert active.sum() >= 15 * 50 and float(log["surge_m_s"][active][-1]) > 0.5   # it drove the boat
