"""``sitl`` may use the companion's pure pieces, never its runtime, and never ``smc_tools``."""
import subprocess
import sys


def test_sitl_bridge_imports_neither_the_companion_runtime_nor_smc_tools():
    code = ("import sys, sitl.cli, sitl.bridge.cli, sitl.bridge.server, sitl.bridge.plant; "
            "bad = [m for m in sys.modules if m.startswith(('smc_tools', 'companion.runtime'))]; print(bad)")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0 and r.stdout.strip() == "[]", r.stdout + r.stderr
