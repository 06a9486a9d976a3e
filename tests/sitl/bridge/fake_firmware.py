"""A small fake of the firmware's side of ArduPilot's JSON backend (readme: servo frames out,
one JSON line back per frame), and ``sitl bridge`` started as a real process on a free port."""
from __future__ import annotations

import json
import re
import signal
import socket
import subprocess
import sys
import time

from sitl.bridge.protocol import MAGIC_16, encode_servo_frame


class BridgeProcess:
    def __init__(self, *args: str, vehicle: str = "mu_asv", port: int = 0):
        self.cmd = [sys.executable, "-m", "sitl.cli", "bridge", "--vehicle", vehicle, "--port", str(port),
                    "--exit-after", "120", *args]
        self.proc = subprocess.Popen(self.cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        self.lines: list[str] = []
        self.port = None
        deadline = time.monotonic() + 20
        while time.monotonic() < deadline:
            line = self.proc.stdout.readline()
            if not line:
                break
            self.lines.append(line.rstrip())
            if m := re.search(r"JSON physics on udp 127\.0\.0\.1:(\d+)", line):
                self.port = int(m.group(1))
            if line.startswith("sitl bridge: ready"):
                return
        self.proc.kill()
        raise RuntimeError(f"sitl bridge did not start: {self.lines} {self.proc.communicate()[1]}")

    def stop(self, sig=signal.SIGINT, timeout_s: float = 10.0) -> tuple[int, dict, str]:
        """Signal it; its exit status, its closing stats line (JSON) and its stderr."""
        if self.proc.poll() is None:
            self.proc.send_signal(sig)
        try:
            out, err = self.proc.communicate(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            out, err = self.proc.communicate()
        last = [ln for ln in out.splitlines() if ln.startswith("{")]
        return self.proc.returncode, json.loads(last[-1]) if last else {}, err


class FakeFirmware:
    """Sends servo frames from its own UDP port, as SIM_JSON.cpp does, and reads the replies."""

    def __init__(self, port: int, rate_hz: int = 200):
        self.addr = ("127.0.0.1", port)
        self.rate_hz = rate_hz
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(2.0)

    def send(self, frame_count: int, pwm=(1500,) * 16, magic: int = MAGIC_16, rate_hz: int | None = None) -> None:
        self.sock.sendto(encode_servo_frame(rate_hz or self.rate_hz, frame_count, pwm, magic), self.addr)

    def raw(self, data: bytes) -> None:
        self.sock.sendto(data, self.addr)

    def reply(self) -> dict:
        data = self.sock.recv(4096)
        assert data.startswith(b"\n") and data.endswith(b"\n"), data
        return json.loads(data)

    def no_reply(self, wait_s: float = 0.3) -> bool:
        self.sock.settimeout(wait_s)
        try:
            self.sock.recv(4096)
            return False
        except socket.timeout:
            return True
        finally:
            self.sock.settimeout(2.0)

    def frame(self, frame_count: int, **kw) -> dict:
        self.send(frame_count, **kw)
        return self.reply()

    def close(self) -> None:
        self.sock.close()
