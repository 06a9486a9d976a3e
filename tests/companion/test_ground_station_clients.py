"""Real ground-station clients, real processes: MAVSDK-Python 4 uploads a mission to the SITL with
``mission_raw``, the companion (``--mission autopilot``) downloads and flies it in wind and waves,
and an upload mid-mission is picked up; a pymavlink ground station on the companion's ``--gcs``
endpoint sees the progress (MISSION_ITEM_REACHED, STATUSTEXT) from the companion's component."""
import asyncio
import csv
import math
import re
import subprocess
import sys
import threading
import time

import numpy as np
import pytest
from pymavlink import mavutil

from companion.config.controller import load_controller
from companion.config.live_params import table
from companion.statustext import Reassembly
from tests.sitl.sitl_process import NO_WATCHDOG, SitlProcess, gcs_env
from tests.ports import free_udp_port

pytestmark = pytest.mark.integration
SPEEDUP = 5.0
# the loop's watchdog is not under test: a stall of this shared machine must not release the outputs
LAT0, LON0 = 35.0, 139.8
M_LAT = 1 / 111320.0
M_LON = 1 / (111320.0 * math.cos(math.radians(LAT0)))


async def _first(gen, timeout=10.0):
    async def take():
        async for item in gen:
            return item
    return await asyncio.wait_for(take(), timeout)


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
    gcs_port = free_udp_port()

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
                                 "--speedup", str(SPEEDUP), *NO_WATCHDOG, "--gcs", f"udpin:127.0.0.1:{gcs_port}",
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
    assert "Reached waypoint #3. Loiter for 15 seconds" in texts and "companion: mission of 5 items: flying 5, skipping 0" in texts
    rows = list(csv.DictReader(open(tmp_path / "log" / "latest" / "companion.csv")))
    t = np.array([float(r["t_s"]) for r in rows])
    step = [r["step"] for r in rows]
    n, e = np.array([float(r["north_m"]) for r in rows]), np.array([float(r["east_m"]) for r in rows])
    # cross-track on the two legs flown between points (#2 north from home, #4 south back from the
    # loiter), once on the line: the first 10 m of a leg are its capture from wherever the last point
    # was reached (anywhere within its 3 m acceptance radius)
    leg2 = np.array([s == "WAYPOINT #2" for s in step]) & (n > 10.0)
    leg4 = np.array([s == "WAYPOINT #4" for s in step]) & (n < 15.0)
    xt = np.concatenate([np.abs(e[leg2]), np.abs(e[leg4] - 25.0)])
    assert leg2.sum() > 50 and leg4.sum() > 50 and np.percentile(xt, 95) < 2.5, np.percentile(xt, 95)
    # LOITER_TIME #3: 15 s holding at (25, 25) from the tick it got there to the next leg
    held = np.array([s == "LOITER #3" for s in step]) & np.array([r["sp_hold_north_m"] != "" for r in rows])
    held_s = t[held][-1] - t[held][0]
    assert abs(held_s - 15.0) < 0.2, held_s


def test_mavproxy_through_the_companions_gcs_endpoint_loads_a_mission_sets_a_gain_and_shows_whole_statustext(tmp_path):
    """MAVProxy headless on ``--gcs``: ``wp load`` goes through the companion to the autopilot, ``wp list``
    reads it back, the companion sees the upload's MISSION_ACK, downloads it again and flies it; its
    STATUSTEXT over 50 characters arrive whole; ``param show`` / ``param set`` of a companion gain on
    its component (191), out of range refused with the YAML's own message."""
    from pathlib import Path
    gcs_port = free_udp_port()
    wp = tmp_path / "mission.txt"
    lat, lon = LAT0 + 20 * M_LAT, LON0
    wp.write_text("QGC WPL 110\n"
                  f"0\t1\t0\t16\t0\t0\t0\t0\t{LAT0:.7f}\t{LON0:.7f}\t0\t1\n"
                  f"1\t0\t3\t16\t0\t2\t0\t0\t{lat:.7f}\t{lon:.7f}\t0\t1\n"
                  f"2\t0\t3\t21\t0\t0\t0\t0\t{lat:.7f}\t{lon:.7f}\t0\t1\n"
                  f"3\t0\t3\t17\t0\t0\t0\t0\t{lat:.7f}\t{lon:.7f}\t0\t1\n")
    with SitlProcess(vehicle="mu_asv", speedup=SPEEDUP, endpoints=("tcpin:127.0.0.1:0",), exit_after_s=200) as sitl:
        comp = subprocess.Popen([sys.executable, "-m", "companion.cli", "run", "--connect",
                                 f"tcp:127.0.0.1:{sitl.tcp_port}", "--vehicle", "mu_asv", "--controller",
                                 "mu_asv_station", "--mission", "autopilot", "--arm", "--clock", "vehicle",
                                 "--speedup", str(SPEEDUP), *NO_WATCHDOG, "--gcs", f"udpin:127.0.0.1:{gcs_port}",
                                 "--set-override-timeout", "--log-level", "info"],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=gcs_env(tmp_path))
        mp = subprocess.Popen([sys.executable, str(Path(sys.executable).parent / "mavproxy.py"),
                               f"--master=udpout:127.0.0.1:{gcs_port}", "--nowait", "--streamrate=-1"],
                              stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                              cwd=tmp_path, env=gcs_env(tmp_path))

        def send(cmd, wait_s):
            mp.stdin.write(cmd + "\n")
            mp.stdin.flush()
            time.sleep(wait_s)
        try:
            time.sleep(8.0)   # the companion's start-up (EKF, arming) and MAVProxy's parameter fetch
            # MAVProxy's console prints the STATUSTEXT of its target component only (the autopilot's,
            # found from the first heartbeat); 0 = every component of the boat, the companion's 191 too
            send("set target_component 0", 0.5)
            send(f"wp load {wp}", 4.0)
            send("wp list", 3.0)
            # the companion's gains: its own component's parameters
            send("set target_component 191", 0.5)
            send("param fetch", 3.0)
            send("param show ALONG_S11", 0.5)
            send("param set ALONG_S11 12.5", 1.0)
            send("param set ALONG_S11 100000", 1.0)
            send("param show ALONG_S11", 0.5)
            send("exit", 0.5)
            out = mp.communicate(timeout=20)[0]
        finally:
            for p in (mp, comp):
                if p.poll() is None:
                    p.terminate()
                    try:
                        p.wait(20)
                    except subprocess.TimeoutExpired:
                        p.kill()
                        p.wait()
            err = comp.stderr.read()
            comp.stdout.close()
            comp.stderr.close()
    assert "Sent all 4 waypoints" in out or "Loaded 4 waypoints" in out, out[-3000:]
    assert "Saved 4 waypoints" in out, out[-3000:]              # wp list: what the autopilot now holds
    # the upload went through the companion: it saw the autopilot's MISSION_ACK and downloaded it again
    assert "mission: a ground station changed the mission: downloading again" in err, err[-2000:]
    # and told the operator, whole: 51 characters in two MAVLink 2 chunks, joined by MAVProxy
    whole = "companion: mission of 3 items: flying 2, skipping 1"
    assert len(whole) > 50 and f"AP: {whole}\n" in out, out[-3000:]
    assert "AP: companion: skipped #2 LAND: a boat does not land" in out
    assert "AP: Reached waypoint #1" in out                    # and flew it
    # the companion's gains through the parameter protocol: listed, shown, set, out of range refused
    n = len(table(load_controller("mu_asv_station")))     # every live gain of the file (64)
    assert f"Received {n} parameters" in out
    assert re.search(r"ALONG_S11\s+14\.0\n", out) and re.search(r"ALONG_S11\s+12\.5\n", out), out[-2000:]
    assert "AP: companion: ALONG_S11 = 12.5 (was 14)" in out
    assert "AP: companion: ALONG_S11 100000 refused: 100000.0 is out of range; allowed 1e-06 .. 10000" in out
    assert out.index("refused") < [m.start() for m in re.finditer(r"ALONG_S11\s+12\.5", out)][-1]


def _companion(port, gcs_port, tmp_path, *extra):
    return subprocess.Popen([sys.executable, "-m", "companion.cli", "run", "--connect", f"tcp:127.0.0.1:{port}",
                             "--vehicle", "mu_asv", "--controller", "mu_asv_station", "--arm", "--clock", "vehicle",
                             "--speedup", str(SPEEDUP), *NO_WATCHDOG, "--gcs", f"udpin:127.0.0.1:{gcs_port}",
                             "--set-override-timeout", *extra],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=gcs_env(tmp_path))


def _stop(proc):
    if proc.poll() is None:
        proc.terminate()
    try:
        out, err = proc.communicate(timeout=30)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, err = proc.communicate()
    return out, err


def test_mavsdk_goto_location_and_a_raw_do_reposition_move_the_hold_point(tmp_path):
    """MAVSDK's ``goto_location`` through the companion's endpoint (it asks for GUIDED first, then
    DO_REPOSITION: the companion answers both and keeps the autopilot in MANUAL), then its
    ``set_current_speed`` and a raw COMMAND_INT DO_REPOSITION: each time the boat is inside the
    acceptance radius within the time the distance and the speed give (plus starting, turning and
    the slow last 8 m)."""
    from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
    from mavsdk.asyncio.plugins.action import ActionAsync
    from mavsdk.asyncio.plugins.telemetry import TelemetryAsync
    from mavsdk.plugins.telemetry import FlightMode
    gcs_port = free_udp_port()
    radius_m = 3.0      # mu_asv_station's guidance.acceptance_radius_m (the default)

    def budget_s(dist_m, speed_m_s):
        # cruise at the set speed, plus 12 s: ~5 s to get up to speed and turn from rest behind the 2 s
        # main drive, and the approach (from 8 m out at distance / 8 s: 8 ln(8/3) = 7.8 s for the last 5 m)
        return dist_m / speed_m_s + 12.0

    async def scenario():
        cfg = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
        async with Mavsdk(cfg) as mavsdk:
            await mavsdk.add_any_connection(f"udpout://127.0.0.1:{gcs_port}")
            system = await mavsdk.first_autopilot(timeout_s=30.0)
            act, tel = ActionAsync(system), TelemetryAsync(system)
            results = []

            async def arrive(n, e, speed):
                # bounded in wall time: a companion that stopped must fail the test, not hang it
                try:
                    return await asyncio.wait_for(_arrive(n, e, speed), 60.0)
                except asyncio.TimeoutError:
                    return math.nan, math.inf

            async def _arrive(n, e, speed):
                t0, start = time.monotonic(), await _first(tel.subscribe_position())
                d0 = math.hypot((start.latitude_deg - LAT0) / M_LAT - n, (start.longitude_deg - LON0) / M_LON - e)
                async for pos in tel.subscribe_position():
                    d = math.hypot((pos.latitude_deg - LAT0) / M_LAT - n, (pos.longitude_deg - LON0) / M_LON - e)
                    if d < radius_m:
                        return d0, (time.monotonic() - t0) * SPEEDUP
                    if (time.monotonic() - t0) * SPEEDUP > 3 * budget_s(d0, speed):
                        return d0, math.inf
            await asyncio.sleep(12.0 / SPEEDUP + 6.0)    # the companion's start-up: EKF, arming, commanding
            await act.goto_location(LAT0 + 25 * M_LAT, LON0, 0.0, float("nan"))
            results.append(("goto_location", 1.0, *await arrive(25.0, 0.0, 1.0)))
            assert await _first(tel.subscribe_flight_mode()) == FlightMode.MANUAL   # the autopilot stayed
            await act.set_current_speed(1.5)
            # a raw DO_REPOSITION (COMMAND_INT, as QGroundControl's "Go to location" sends it)
            raw = mavutil.mavlink_connection(f"udpout:127.0.0.1:{gcs_port}", source_system=255, source_component=190)
            raw.mav.heartbeat_send(6, 8, 0, 0, 0)
            raw.mav.command_int_send(1, 1, mavutil.mavlink.MAV_FRAME_GLOBAL_INT, mavutil.mavlink.MAV_CMD_DO_REPOSITION,
                                     0, 0, -1, 1, 0, float("nan"), int(round((LAT0 + 25 * M_LAT) * 1e7)),
                                     int(round((LON0 + 30 * M_LON) * 1e7)), 0.0)
            ack = raw.recv_match(type="COMMAND_ACK", blocking=True, timeout=5)
            results.append(("DO_REPOSITION", 1.5, *await arrive(25.0, 30.0, 1.5)))
            raw.close()
            return results, ack
    with SitlProcess("--wind", "5,30", "--waves", "0.2", "--seed", "3", vehicle="mu_asv", speedup=SPEEDUP,
                     endpoints=("tcpin:127.0.0.1:0",), exit_after_s=300) as sitl:
        proc = _companion(sitl.tcp_port, gcs_port, tmp_path)
        try:
            results, ack = asyncio.run(scenario())
            still_running = proc.poll() is None
        finally:
            out, err = _stop(proc)
    assert still_running and "aborted" not in err, err[-2000:]   # no runaway fault on the way
    assert ack is not None and ack.command == mavutil.mavlink.MAV_CMD_DO_REPOSITION and ack.result == 0
    for what, speed, d0, t in results:
        assert d0 > 20.0 and t <= budget_s(d0, speed), (what, d0, t, budget_s(d0, speed), err[-2000:])


def test_the_rc_switch_engages_and_disengages_the_companion_bumpless(tmp_path):
    """Real processes: SIM_RC7 flipped on the SITL (as a pilot's switch) puts the companion
    (``engage: {source: rc, rc_channel: 7}``) in and out of command soon after the RC_CHANNELS
    that shows it (10 Hz; within two ticks of it on simulated time: test_operator.py), outputs
    slewing from the autopilot's neutral (10 us/tick)."""
    import yaml
    from companion.config.controller import CONTROLLER_DIR
    data = yaml.safe_load((CONTROLLER_DIR / "mu_asv_station.yaml").read_text())
    data["engage"] = {"source": "rc", "rc_channel": 7}
    ctrl = tmp_path / "engage_rc.yaml"
    ctrl.write_text(yaml.safe_dump(data))
    tick_s = 0.02
    with SitlProcess("--param", "SIM_RC7=1000", vehicle="mu_asv", speedup=SPEEDUP, endpoints=("tcpin:127.0.0.1:0",),
                     exit_after_s=200) as sitl:
        proc = subprocess.Popen([sys.executable, "-m", "companion.cli", "run", "--connect",
                                 f"tcp:127.0.0.1:{sitl.tcp_port}", "--vehicle", "mu_asv", "--controller", str(ctrl),
                                 "--arm", "--clock", "vehicle", "--speedup", str(SPEEDUP), *NO_WATCHDOG,
                                 "--set-override-timeout",
                                 "--log", str(tmp_path / "log")],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=gcs_env(tmp_path))
        watcher = mavutil.mavlink_connection(f"tcp:127.0.0.1:{sitl.tcp_port}", source_system=250)
        try:
            watcher.wait_heartbeat(timeout=10)
            watcher.mav.command_long_send(1, 1, 511, 0, 65, 20_000, 0, 0, 0, 0, 0)   # RC_CHANNELS at 50 Hz here

            def flip(us):
                """(the last RC_CHANNELS still showing the old position, the first showing ``us``), in
                the autopilot's time: the switch moved between the two (this watcher's stream is 50 Hz,
                the companion's own 10 Hz one may show it first)"""
                watcher.mav.param_set_send(1, 1, b"SIM_RC7", us, mavutil.mavlink.MAV_PARAM_TYPE_REAL32)
                before = None
                while True:
                    m = watcher.recv_match(type="RC_CHANNELS", blocking=True, timeout=5)
                    assert m is not None
                    if m.chan7_raw == us:
                        return before, m.time_boot_ms / 1000.0
                    before = m.time_boot_ms / 1000.0
            time.sleep(20.0 / SPEEDUP + 4.0)      # start-up: EKF, arming; the switch is down: it waits
            still_down, t_on = flip(1900)
            time.sleep(10.0 / SPEEDUP)
            _, t_off = flip(1000)
            time.sleep(3.0 / SPEEDUP)
        finally:
            watcher.close()
            out, err = _stop(proc)
    rows = list(csv.DictReader(open(tmp_path / "log" / "latest" / "companion.csv")))
    t = np.array([float(r["t_s"]) for r in rows])
    driving = np.array([any(r[k] != "" for k in r if k.startswith("pwm_")) for r in rows])
    assert still_down is not None and t_on - still_down <= 0.05    # the flip seen within 2.5 ticks
    # never engaged while down: nothing sent.  The log's stamps are the companion's estimate of the
    # autopilot's time (from ATTITUDE, 50 Hz, extrapolated between), which may trail it by a tick
    # or two; the CI once saw the first driving row stamped a tick before the watcher's first "up"
    assert not driving[t <= still_down - 2 * tick_s].any(), err[-2000:]
    on = t[(t >= t_on) & driving][0]
    off = t[(t >= t_off) & ~driving][0]
    # the companion's RC_CHANNELS come at 10 Hz (its own stream); then the next tick: that exact
    # figure (one RC period + 2 ticks) is asserted on simulated time (tests/companion/runtime/
    # test_operator.py); here, real processes at SPEEDUP x real time, a second job on the machine
    # delays the companion's reading (0.27 s of vehicle time seen at load ~8 against 0.16): a smoke
    # bound of half a second, five RC periods
    assert on - t_on <= 0.5, on - t_on
    assert off - t_off <= 0.5, off - t_off
    pwm_cols = [k for k in rows[0] if k.startswith("pwm_")]
    first = [i for i in range(len(rows)) if t[i] >= on][: int(2.0 / tick_s)]
    pwm = np.array([[1500.0] * len(pwm_cols)] + [[float(rows[i][k]) for k in pwm_cols] for i in first])
    assert np.abs(np.diff(pwm, axis=0)).max() <= 10.0 + 1e-6   # bumpless: at most the slew per tick
