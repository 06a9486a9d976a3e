"""Real ground-station clients, real processes: MAVSDK-Python 4 uploads a mission to the SITL with
``mission_raw``, the companion (``--mission autopilot``) downloads and flies it in wind and waves,
and an upload mid-mission is picked up; a pymavlink ground station on the companion's ``--gcs``
endpoint sees the progress (MISSION_ITEM_REACHED, STATUSTEXT) from the companion's component."""
import asyncio
import csv
import math
import socket
import subprocess
import sys
import threading
import time

import numpy as np
import pytest
from pymavlink import mavutil

from companion.statustext import Reassembly
from tests.sitl.sitl_process import SitlProcess, gcs_env

pytestmark = pytest.mark.integration
SPEEDUP = 5.0
LAT0, LON0 = 35.0, 139.8
M_LAT = 1 / 111320.0
M_LON = 1 / (111320.0 * math.cos(math.radians(LAT0)))


def _free_udp_port() -> int:
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


def _raw(seq, cmd, n=0.0, e=0.0, p1=0.0, p2=0.0, frame=6):
    from mavsdk.plugins.mission_raw import MissionItem
    return MissionItem(seq, frame, cmd, int(seq == 0), 1, p1, p2, 0.0, float("nan") if cmd == 17 else 0.0,
                       int(round((LAT0 + n * M_LAT) * 1e7)), int(round((LON0 + e * M_LON) * 1e7)), 0.0, 0)


FIRST = [(0, 16), (1, 178, 0, 0, 0, 1.0, 2), (2, 16, 25.0, 0.0, 0, 2.0), (3, 19, 25.0, 25.0, 15.0), (4, 16, 0.0, 25.0),
         (5, 17, 0.0, 25.0)]
SECOND = [(0, 16), (1, 16, 0.0, 50.0), (2, 17, 0.0, 50.0)]


class GcsListener(threading.Thread):
    """A ground station on the companion's endpoint: what the companion's component (191) sends."""

    def __init__(self, port: int):
        super().__init__(daemon=True)
        self.conn = mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=255, source_component=190)
        self.texts: list[tuple[float, str]] = []
        self.reached: list[int] = []
        self.running = True
        self._r = Reassembly()

    def run(self):
        last_beat = 0.0
        while self.running:
            if time.monotonic() - last_beat > 0.5:   # the companion's udpin answers the last peer
                self.conn.mav.heartbeat_send(6, 8, 0, 0, 0)
                last_beat = time.monotonic()
            m = self.conn.recv_match(blocking=True, timeout=0.2)
            if m is None or m.get_srcComponent() != 191:
                continue
            if m.get_type() == "STATUSTEXT":
                t = self._r.add(1, m.id, m.chunk_seq, m.text.encode())
                if t:
                    self.texts.append((time.monotonic(), t))
            elif m.get_type() == "MISSION_ITEM_REACHED":
                self.reached.append(m.seq)

    def stop(self):
        self.running = False
        self.join(2.0)
        self.conn.close()


def test_mavsdk_uploads_the_companion_flies_it_and_picks_up_a_new_upload(tmp_path):
    from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
    from mavsdk.asyncio.plugins.mission_raw import MissionRawAsync
    gcs_port = _free_udp_port()

    async def upload(port, plan):
        cfg = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
        async with Mavsdk(cfg) as mavsdk:
            await mavsdk.add_any_connection(f"tcpout://127.0.0.1:{port}")
            system = await mavsdk.first_autopilot(timeout_s=10.0)
            await MissionRawAsync(system).upload_mission([_raw(*p) for p in plan])

    with SitlProcess("--wind", "5,30", "--waves", "0.2", "--seed", "3", vehicle="mu_asv", speedup=SPEEDUP,
                     endpoints=("tcpin:127.0.0.1:0",), exit_after_s=300) as sitl:
        asyncio.run(upload(sitl.tcp_port, FIRST))
        listener = GcsListener(gcs_port)
        listener.start()
        proc = subprocess.Popen([sys.executable, "-m", "companion.cli", "run", "--connect",
                                 f"tcp:127.0.0.1:{sitl.tcp_port}", "--vehicle", "mu_asv", "--controller",
                                 "mu_asv_station", "--mission", "autopilot", "--arm", "--clock", "vehicle",
                                 "--speedup", str(SPEEDUP), "--gcs", f"udpin:127.0.0.1:{gcs_port}",
                                 "--set-override-timeout", "--log", str(tmp_path / "log")],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=gcs_env(tmp_path))
        try:
            deadline = time.monotonic() + 150.0 / SPEEDUP + 60.0
            while time.monotonic() < deadline and 5 not in listener.reached and proc.poll() is None:
                time.sleep(0.2)
            assert listener.reached == [2, 3, 4, 5], (listener.reached, listener.texts)
            t_up = time.monotonic()
            asyncio.run(upload(sitl.tcp_port, SECOND))
            t_acked = time.monotonic()
            while time.monotonic() < t_acked + 5.0 and not any("mission of 2 items" in t for _, t in listener.texts):
                time.sleep(0.05)
        finally:
            proc.terminate()
            out, err = proc.communicate(timeout=30)
            listener.stop()
    picked = [ts for ts, t in listener.texts if "mission of 2 items" in t]
    assert picked, (listener.texts, err[-2000:])
    # from the upload's end (MAVSDK returned) to the companion's announcement, in vehicle seconds
    assert (picked[0] - t_acked) * SPEEDUP <= 2.0, (picked[0] - t_acked, t_acked - t_up)
    texts = [t for _, t in listener.texts]
    assert "Reached waypoint #3 dist" in " ".join(texts) and "companion: mission of 5 items: flying 5, skipping 0" in texts
    rows = list(csv.DictReader(open(tmp_path / "log" / "latest" / "companion.csv")))
    t = np.array([float(r["t_s"]) for r in rows])
    step = [r["step"] for r in rows]
    n, e = np.array([float(r["north_m"]) for r in rows]), np.array([float(r["east_m"]) for r in rows])
    # cross-track on the two legs flown between points (#2 north from home, #4 south-east back)
    leg2 = np.array([s == "WAYPOINT #2" for s in step]) & (n > 5.0)
    leg4 = np.array([s == "WAYPOINT #4" for s in step]) & (n < 20.0)
    xt = np.concatenate([np.abs(e[leg2]), np.abs(e[leg4] - 25.0)])
    assert leg2.sum() > 50 and leg4.sum() > 50 and np.percentile(xt, 95) < 2.5, np.percentile(xt, 95)
    # LOITER_TIME #3: 15 s holding at (25, 25) from the tick it got there to the next leg
    held = np.array([s == "LOITER #3" for s in step]) & np.array([r["sp_hold_north_m"] != "" for r in rows])
    held_s = t[held][-1] - t[held][0]
    assert abs(held_s - 15.0) < 0.2, held_s
