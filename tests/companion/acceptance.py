"""Run ``companion run`` against the SITL's autopilot: in this process on simulated time (the
default: exact, and a busy machine changes nothing), or as two processes over TCP, UDP or a serial
pseudo-terminal with the truth watched on a second link."""
from __future__ import annotations

import math
import subprocess
import sys
import threading
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml
from pymavlink import mavutil

from companion.plot import read_log
from tests.companion.sim_world import SimAutopilot
from tests.sitl.sitl_process import NO_WATCHDOG, SitlProcess


class Observer(threading.Thread):
    """A ground station on its own TCP connection, recording the SITL's (noise-free) position
    messages: LOCAL_POSITION_NED velocities and GLOBAL_POSITION_INT heading are the true state."""

    def __init__(self, port: int):
        super().__init__(daemon=True)
        self.conn = mavutil.mavlink_connection(f"tcp:127.0.0.1:{port}", source_system=250, source_component=190)
        self.rows: list[tuple] = []
        self.attitude: list[tuple] = []
        self.stop_flag = False
        self._hdg = 0.0

    def run(self):
        c = self.conn
        c.wait_heartbeat(timeout=10)
        for msg_id in (32, 33, 30):
            c.mav.command_long_send(1, 1, 511, 0, msg_id, 50_000, 0, 0, 0, 0, 0)
        while not self.stop_flag:
            m = c.recv_match(blocking=True, timeout=0.2)
            if m is None:
                continue
            if m.get_type() == "GLOBAL_POSITION_INT":
                self._hdg = math.radians(m.hdg / 100.0)
            elif m.get_type() == "LOCAL_POSITION_NED":
                surge = m.vx * math.cos(self._hdg) + m.vy * math.sin(self._hdg)
                self.rows.append((m.time_boot_ms / 1000.0, m.x, m.y, surge, self._hdg))
            elif m.get_type() == "ATTITUDE":
                self.attitude.append((m.time_boot_ms / 1000.0, m.rollspeed))
        c.close()

    def arrays(self) -> dict[str, np.ndarray]:
        a = np.array(self.rows)
        return {"t": a[:, 0], "north": a[:, 1], "east": a[:, 2], "surge": a[:, 3], "heading": np.unwrap(a[:, 4])}


@dataclass
class Run:
    truth: dict
    log: dict
    returncode: int
    stdout: str
    stderr: str
    roll_rate: np.ndarray

    def step_window(self, name: str) -> tuple[float, float]:
        t = self.log["t_s"][self.log["step"] == name]
        return float(t[0]), float(t[-1])

    def truth_in(self, name: str, key: str, skip_s: float = 0.0):
        a, b = self.step_window(name)
        sel = (self.truth["t"] >= a + skip_s) & (self.truth["t"] <= b)
        return self.truth["t"][sel] - a, self.truth[key][sel]


def _in_process(tmp_path: Path, mission: Path, *, plant: str, model: str, controller: str, sitl_args: tuple,
                output: str, extra: tuple) -> Run:
    """``companion run`` as typed, in this process, against ``sitl run``'s autopilot on simulated time."""
    world = SimAutopilot.from_sitl_args(plant, *sitl_args)
    rc, out, err = world.cli("run", "--connect", "udpout:memory:0", "--vehicle", model, "--controller", controller,
                             "--mission", str(mission), "--clock", "vehicle", "--arm", "--log", str(tmp_path / "log"),
                             "--output", output, "--set-override-timeout", *extra)
    x = world.truth_arrays()
    truth = {"t": x["t"], "north": x["north_m"], "east": x["east_m"], "surge": x["surge_m_s"],
             "heading": np.unwrap(x["heading_rad"])}
    csv = tmp_path / "log" / "latest" / "companion.csv"
    return Run(truth, read_log(csv) if csv.exists() else {}, rc, out, err,
               np.column_stack([x["t"], x["roll_rate_rad_s"]]))


def run_mission(tmp_path: Path, *, plant: str, model: str, controller: str, steps: list[dict],
                sitl_args: tuple = (), speedup: float = 10.0, connect: str = "memory", output: str = "rc-override",
                extra: tuple = ()) -> Run:
    """``connect``: ``memory`` (default) runs the command in this process against the simulated
    autopilot on simulated time, its truth the plant's state; ``tcp``, ``udp`` or ``serial`` run
    both as processes over that link at ``speedup``, the truth from a second connection."""
    mission = tmp_path / "mission.yaml"
    mission.write_text(yaml.safe_dump({"name": "acceptance", "steps": steps}))
    if connect == "memory":
        return _in_process(tmp_path, mission, plant=plant, model=model, controller=controller, sitl_args=sitl_args,
                           output=output, extra=extra)
    endpoints = ("tcpin:127.0.0.1:0", "udpin:127.0.0.1:0", "pty")
    with SitlProcess(*sitl_args, vehicle=plant, speedup=speedup, endpoints=endpoints) as sitl:
        url = {"tcp": f"tcp:127.0.0.1:{sitl.tcp_port}", "udp": f"udpout:127.0.0.1:{sitl.udp_port}",
               "serial": f"{sitl.pty_path},115200"}[connect]
        obs = Observer(sitl.tcp_port)
        obs.start()
        total = sum(s["duration_s"] for s in steps)
        proc = subprocess.run([sys.executable, "-m", "companion.cli", "run", "--connect", url, "--vehicle", model,
                               "--controller", controller, "--mission", str(mission), "--clock", "vehicle",
                               "--speedup", str(speedup), "--arm", "--log", str(tmp_path / "log"),
                               "--output", output, "--set-override-timeout",
                               # at 10x, 3 periods are 6 ms of wall time: this shared machine's scheduler and disk
                               # hiccups would trip the overrun failsafe; these tests measure control
                               *NO_WATCHDOG, *extra],
                              capture_output=True, text=True, timeout=60 + 3 * total / speedup)
        time.sleep(0.2)
        obs.stop_flag = True
        obs.join(5)
    log = read_log(tmp_path / "log" / "latest" / "companion.csv") if (tmp_path / "log" / "latest" / "companion.csv").exists() else {}
    att = np.array(obs.attitude) if obs.attitude else np.zeros((0, 2))
    return Run(obs.arrays() if obs.rows else {}, log, proc.returncode, proc.stdout, proc.stderr, att)
