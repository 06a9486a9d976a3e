"""Start ``sitl run`` as a real process on ephemeral ports; always stopped on exit."""
from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time

# the companion's overrun watchdog at its widest (100 periods: 400 ms of wall time at 5x, 250 ms
# for a 40 Hz loop at 10x: the longest tick gap measured there beside a CPU hog was 82 ms), for
# every companion process whose test is not about the watchdog: a loaded CI on this shared
# 2-core machine stalls a process for 60 ms now and then (the default at 5x is 15 periods)
NO_WATCHDOG = ("--overrun-periods", "100")


class SitlProcess:
    def __init__(self, *args: str, vehicle: str = "mu_asv", speedup: float = 1.0,
                 endpoints=("tcpin:127.0.0.1:0", "udpin:127.0.0.1:0", "pty"), exit_after_s: float = 180.0):
        cmd = [sys.executable, "-m", "sitl.cli", "run", "--vehicle", vehicle, "--speedup", str(speedup),
               "--exit-after", str(exit_after_s)]
        for ep in endpoints:
            cmd += ["--mavlink", ep]
        cmd += list(args)
        self.cmd = cmd
        self.proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        self.tcp_port = self.udp_port = self.pty_path = None
        self.lines: list[str] = []
        deadline = time.monotonic() + 20.0
        while time.monotonic() < deadline:
            line = self.proc.stdout.readline()
            if not line:
                break
            self.lines.append(line.rstrip())
            if m := re.match(r"sitl: tcpin 127\.0\.0\.1:(\d+)", line):
                self.tcp_port = int(m.group(1))
            elif m := re.match(r"sitl: udpin 127\.0\.0\.1:(\d+)", line):
                self.udp_port = int(m.group(1))
            elif m := re.match(r"sitl: serial (\S+)", line):
                self.pty_path = m.group(1)
            elif line.startswith("sitl: ready"):
                return
        self.stop()
        raise RuntimeError(f"sitl did not start: {self.lines} {self.proc.stderr.read()}")

    def stop(self, timeout_s: float = 5.0) -> int:
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(timeout_s)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        for stream in (self.proc.stdout, self.proc.stderr):
            if stream:
                stream.close()
        return self.proc.returncode

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.stop()


def gcs_env(tmp_path) -> dict:
    """An environment whose HOME is a temporary folder (MAVProxy and MAVSDK write caches there)."""
    env = dict(os.environ)
    env["HOME"] = str(tmp_path)
    return env
