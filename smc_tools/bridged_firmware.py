"""The REAL ArduPilot Rover firmware (``../shared/ardupilot``) flying one of our hulls:
``sitl bridge`` (our plant, the sea) as its JSON physics, ``run-sitl rover --model
JSON:127.0.0.1 --defaults-extra params/firmware/<vehicle>.parm`` as the autopilot.

Both are processes of their own, stopped by their PIDs; the firmware boots once something
connects to its SERIAL0 (TCP 5760 + 10 N).  ``restart_firmware`` kills and starts the firmware
again on the same instance while the bridge runs on (the bridge must notice and reset)."""
from __future__ import annotations

import json
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
FIRMWARE_PARAMS = REPO / "params" / "firmware"
HOME_NORTH = "-35.363261,149.165230,584,0"   # run-sitl's home; heading 0, as the plant starts


def ardupilot_dir() -> Path | None:
    """``../shared/ardupilot`` beside the repository (the project's layout), else /work/shared/ardupilot."""
    for d in (REPO.parent / "shared" / "ardupilot", Path("/work/shared/ardupilot")):
        if (d / "run-sitl").is_file():
            return d
    return None


def firmware_params(vehicle: str) -> Path:
    return FIRMWARE_PARAMS / f"{vehicle}.parm"


def listening_tcp(port: int) -> bool:
    """A TCP socket in LISTEN on ``port`` (Linux /proc/net/tcp state 0A), seen without connecting
    (connecting to SERIAL0 would start the boot)."""
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        try:
            lines = Path(table).read_text().splitlines()[1:]
        except OSError:
            continue
        for line in lines:
            fields = line.split()
            if fields[3] == "0A" and int(fields[1].rsplit(":", 1)[1], 16) == port:
                return True
    return False


def _stop(proc: subprocess.Popen, sig=signal.SIGTERM, timeout_s: float = 10.0) -> None:
    if proc.poll() is None:
        proc.send_signal(sig)
        try:
            proc.wait(timeout_s)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


class BridgedFirmware:
    def __init__(self, vehicle: str, instance: int, workdir: Path, speedup: float = 5.0,
                 sea_args: list[str] | tuple[str, ...] = (), seed: int = 0, env: dict | None = None,
                 extra_params: list[Path] | tuple[Path, ...] = ()):
        self.ardupilot = ardupilot_dir()
        if self.ardupilot is None:
            raise FileNotFoundError("the real ArduPilot SITL firmware is not here (../shared/ardupilot/run-sitl "
                                    "relative to the repository, or /work/shared/ardupilot)")
        self.vehicle, self.instance, self.speedup, self.env = vehicle, instance, speedup, env
        # more --defaults-extra files after the vehicle's (run-sitl appends them: later files win)
        self.extra_params = [Path(p) for p in extra_params]
        self.workdir = Path(workdir)
        self.workdir.mkdir(parents=True, exist_ok=True)
        self.serial0, self.serial1 = 5760 + 10 * instance, 5762 + 10 * instance
        self.truth_csv = self.workdir / "truth.csv"
        for port in (self.serial0, self.serial1):
            with socket.socket() as s:
                if s.connect_ex(("127.0.0.1", port)) == 0:
                    raise RuntimeError(f"port {port} is already in use: another firmware instance -I {instance} runs")
        self.firmware: subprocess.Popen | None = None   # set before the bridge: stop() on its failure reads it
        self.starts = 0
        self.bridge_log = open(self.workdir / "bridge.err", "w")
        self.bridge = subprocess.Popen(
            [sys.executable, "-m", "sitl.cli", "bridge", "--vehicle", vehicle, "--instance", str(instance),
             "--seed", str(seed), "--truth", str(self.truth_csv), *sea_args],
            stdout=subprocess.PIPE, stderr=self.bridge_log, text=True, cwd=REPO)
        self.bridge_lines: list[str] = []
        for line in self.bridge.stdout:
            self.bridge_lines.append(line.rstrip())
            if line.startswith("sitl bridge: ready"):
                break
        else:
            self.stop()
            raise RuntimeError(f"sitl bridge did not start: {self.bridge_lines} {self.bridge_err()}")
        self.start_firmware()

    @property
    def url(self) -> str:
        return f"tcp:127.0.0.1:{self.serial0}"

    def start_firmware(self) -> None:
        self.starts += 1
        log_path = self.workdir / f"firmware{self.starts}.log"
        self.firmware_log = open(log_path, "w")
        self.firmware = subprocess.Popen(
            [str(self.ardupilot / "run-sitl"), "rover", "-I", str(self.instance), "--speedup", f"{self.speedup:g}",
             "--model", "JSON:127.0.0.1", "--home", HOME_NORTH, "--defaults-extra", str(firmware_params(self.vehicle)),
             *[a for p in self.extra_params for a in ("--defaults-extra", str(p))],
             "--workdir", str(self.workdir / f"fw{self.starts}")],
            stdout=self.firmware_log, stderr=subprocess.STDOUT, env=self.env)
        deadline = time.monotonic() + 15
        while time.monotonic() < deadline:
            if listening_tcp(self.serial0):
                return
            if self.firmware.poll() is not None:
                break
            time.sleep(0.05)
        self.stop()
        raise RuntimeError(f"the firmware did not listen on {self.serial0}: {log_path.read_text()[-2000:]}")

    def restart_firmware(self) -> None:
        """Kill the firmware (SIGKILL: no goodbye) and start it again on the same instance."""
        _stop(self.firmware, signal.SIGKILL)
        self.firmware_log.close()
        deadline = time.monotonic() + 10
        while listening_tcp(self.serial0) and time.monotonic() < deadline:
            time.sleep(0.05)
        self.start_firmware()

    def bridge_err(self) -> str:
        if not self.bridge_log.closed:
            self.bridge_log.flush()
        return (self.workdir / "bridge.err").read_text()

    def firmware_text(self) -> str:
        if not self.firmware_log.closed:
            self.firmware_log.flush()
        return (self.workdir / f"firmware{self.starts}.log").read_text()

    def stop(self) -> dict:
        """Both stopped; the bridge's closing stats (frames, repeats, resets, speed-up, step time)."""
        if self.firmware is not None:
            _stop(self.firmware)
            self.firmware_log.close()
        stats: dict = {}
        if self.bridge.poll() is None:
            self.bridge.send_signal(signal.SIGINT)
            try:
                out, _ = self.bridge.communicate(timeout=10)
            except subprocess.TimeoutExpired:
                self.bridge.kill()
                out, _ = self.bridge.communicate()
            for line in out.splitlines():
                self.bridge_lines.append(line)
                if line.startswith("{"):
                    stats = json.loads(line)
        self.bridge_log.close()
        self.stats = stats
        return stats

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.stop()


def read_truth(path: Path) -> dict[str, list[float]]:
    """The bridge's truth CSV as columns of floats."""
    import csv
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    return {k: [float(r[k]) for r in rows if r[k] not in ("", None)] for k in (rows[0].keys() if rows else [])}


