"""Real ground-station software against the SITL: MAVSDK-Python 4.x and MAVProxy (headless)."""
import asyncio
import re
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.console import Console
from tests.sitl.sitl_process import SitlProcess, gcs_env

pytestmark = pytest.mark.integration


async def _first(gen, timeout=10.0):
    async def take():
        async for item in gen:
            return item
    return await asyncio.wait_for(take(), timeout)


async def _until(gen, predicate, timeout=10.0):
    async def take():
        async for item in gen:
            if predicate(item):
                return item
    return await asyncio.wait_for(take(), timeout)


def test_mavsdk_reads_commands_and_downloads(tmp_path, monkeypatch):
    monkeypatch.setenv("HOME", str(tmp_path))
    from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
    from mavsdk.asyncio.plugins.action import ActionAsync
    from mavsdk.asyncio.plugins.mission_raw import MissionRawAsync
    from mavsdk.asyncio.plugins.param import ParamAsync
    from mavsdk.asyncio.plugins.telemetry import TelemetryAsync
    from mavsdk.plugins.telemetry import FlightMode

    async def scenario(port):
        cfg = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
        async with Mavsdk(cfg) as mavsdk:
            await mavsdk.add_any_connection(f"tcpout://127.0.0.1:{port}")
            system = await mavsdk.first_autopilot(timeout_s=10.0)
            assert system is not None
            tel, act = TelemetryAsync(system), ActionAsync(system)
            par, mis = ParamAsync(system), MissionRawAsync(system)
            pos = await _first(tel.subscribe_position())
            assert pos.latitude_deg == pytest.approx(35.0, abs=1e-4)
            assert pos.longitude_deg == pytest.approx(139.8, abs=1e-4)
            att = await _first(tel.subscribe_attitude_euler())
            assert abs(att.roll_deg) < 2.0 and abs(att.pitch_deg) < 2.0
            bat = await _first(tel.subscribe_battery())
            assert bat.voltage_v == pytest.approx(14.8, abs=0.2) and bat.remaining_percent > 90
            assert await _first(tel.subscribe_flight_mode()) == FlightMode.MANUAL
            assert await _first(tel.subscribe_armed()) is False
            await act.arm()
            assert await _until(tel.subscribe_armed(), lambda a: a) is True
            await act.hold()
            assert await _until(tel.subscribe_flight_mode(), lambda m: m == FlightMode.HOLD) == FlightMode.HOLD
            assert await par.get_param_int("SYSID_MYGCS") == 255
            await par.set_param_float("RC_OVERRIDE_TIME", 2.5)
            assert await par.get_param_float("RC_OVERRIDE_TIME") == pytest.approx(2.5)
            items = await mis.download_mission()
            assert len(items) == 1 and items[0].seq == 0  # ArduPilot's home at seq 0
            await act.disarm()
            assert await _until(tel.subscribe_armed(), lambda a: not a) is False

    with SitlProcess(endpoints=("tcpin:127.0.0.1:0",)) as sitl:
        asyncio.run(scenario(sitl.tcp_port))


def test_mavproxy_headless_drives_the_boat(tmp_path):
    with SitlProcess(vehicle="otter", endpoints=("tcpin:127.0.0.1:0",)) as sitl:
        proc = subprocess.Popen(
            [sys.executable, str(Path(sys.executable).parent / "mavproxy.py"), f"--master=tcp:127.0.0.1:{sitl.tcp_port}",
             "--nowait", "--streamrate=4"],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, cwd=tmp_path,
            env=gcs_env(tmp_path))
        console = Console(proc)
        try:
            # connected and the parameters fetched (under a second job 4 s were once not enough)
            assert console.wait_for(r"Received \d+ parameters"), console.text
            console.wait_for(r"SYSID_MYGCS\s+\d", console.send("param show SYSID_MYGCS"))
            console.wait_for(r"DO_SET_MODE", console.send("mode MANUAL"))
            console.wait_for(r"\bARMED\b", console.send("arm throttle"))
            console.send("rc 3 1700")
            # the otter speeding up: asked for once a second (at most 20 s), not after a fixed 8 s
            for _ in range(20):
                m = console.wait_for(r"groundspeed : ([0-9.]+)", console.send("status VFR_HUD"), timeout_s=5.0)
                if m and float(m.group(1)) > 0.5:
                    break
                time.sleep(1.0)
            console.wait_for(r"Saved \d+ waypoints", console.send("wp list"))
            text = console.end_input(timeout_s=15)
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.wait()
    assert re.search(r"SYSID_MYGCS\s+255", text), text
    assert "Got COMMAND_ACK: COMPONENT_ARM_DISARM: ACCEPTED" in text
    assert "ARMED" in text
    speeds = [float(x) for x in re.findall(r"groundspeed : ([0-9.]+)", text)]
    assert speeds and speeds[-1] > 0.5, text
    assert re.search(r"Saved 1 waypoints", text), text
