"""The bundled SITL as its own process (``python -m sitl.cli run``), on a free UDP port."""
from __future__ import annotations

import re
import subprocess
import sys


def start_sitl(vehicle: str, speedup: float, extra: list[str]) -> tuple[subprocess.Popen, int]:
    proc = subprocess.Popen([sys.executable, "-m", "sitl.cli", "run", "--vehicle", vehicle, "--speedup", str(speedup),
                             "--mavlink", "udpin:127.0.0.1:0", "--exit-after", "300", *extra],
                            stdout=subprocess.PIPE, text=True)
    port = None
    for line in proc.stdout:
        if m := re.match(r"sitl: udpin 127\.0\.0\.1:(\d+)", line):
            port = int(m.group(1))
        if line.startswith("sitl: ready"):
            break
    if port is None:
        proc.kill()
        raise RuntimeError("the SITL did not start")
    return proc, port
