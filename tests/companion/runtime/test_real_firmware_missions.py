"""The companion's mission download and change detection against the REAL ArduPilot Rover firmware
(``../shared/ardupilot``; skipped with the reason when absent): MAVSDK-Python uploads with
``mission_raw`` on SERIAL1, the companion's own ``Operator`` (its link, its pure download state
machine, its conversion) downloads on SERIAL0, and the firmware's MISSION_CURRENT shows what the
companion relies on to see a new upload: ``total`` without home, ``mission_state``, ``mission_mode``.
Instance -I 25 (TCP 6010, 6012)."""
from __future__ import annotations

import asyncio
import math

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from companion.config.controller import load_controller
from companion.config.vehicle import load_vehicle
from companion.mission_plan import Kind, waiting_mission
from companion.mission_protocol import Phase
from companion.runtime.app import Companion
from companion.runtime.clock import WallClock
from companion.runtime.link import AutopilotLink
from tests.companion.runtime.test_real_firmware import ARDUPILOT, Firmware

pytestmark = [pytest.mark.integration, pytest.mark.firmware,
              pytest.mark.skipif(ARDUPILOT is None, reason="the real ArduPilot SITL firmware is not here "
                                 "(../shared/ardupilot/run-sitl relative to the repository, or /work/shared/ardupilot)")]
INSTANCE = 25


def _raw(seq, cmd, lat=0.0, lon=0.0, p1=0.0, p2=0.0, frame=3):
    from mavsdk.plugins.mission_raw import MissionItem
    return MissionItem(seq, frame, cmd, int(seq == 0), 1, p1, p2, 0.0, float("nan") if cmd == 17 else 0.0,
                       int(round(lat * 1e7)), int(round(lon * 1e7)), 0.0, 0)


async def _upload(port: int, items) -> None:
    from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
    from mavsdk.asyncio.plugins.mission_raw import MissionRawAsync
    cfg = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    async with Mavsdk(cfg) as mavsdk:
        await mavsdk.add_any_connection(f"tcpout://127.0.0.1:{port}")
        system = await mavsdk.first_autopilot(timeout_s=20.0)
        await MissionRawAsync(system).upload_mission(items)


def test_the_companion_downloads_the_real_firmwares_mission_and_sees_a_new_upload(tmp_path):
    clock = WallClock()
    with Firmware(tmp_path, instance=INSTANCE) as fw:
        link = AutopilotLink(f"tcp:127.0.0.1:{fw.serial0}", clock)
        assert link.open()
        app = Companion(link, clock, load_vehicle("mu_asv"), load_controller("mu_asv_station"), waiting_mission(),
                        mission_source="autopilot")
        op = app.operator
        currents = []

        def pump_until(pred, timeout_s):
            deadline = clock.wall() + timeout_s
            while clock.wall() < deadline:
                for m in app._pump():
                    if m.get_type() == "MISSION_CURRENT" and m.get_srcComponent() == 1:
                        currents.append((clock.wall(), m))
                op.after_tick(None)
                if pred():
                    return True
                clock.sleep(0.02)
            return False
        try:
            # boot: the empty mission (home only) is downloaded as soon as the firmware talks
            assert pump_until(lambda: op.download.phase == Phase.DONE, 40.0), op.download
            # unlike this project's SITL (home always at seq 0), the real firmware counts 0 before it has a home
            assert op.guide.mission.total == 0 and op.guide.mission.items == ()
            link.send(link.mav.command_long_encode(1, 1, mavlink2.MAV_CMD_GET_HOME_POSITION, 0, 0, 0, 0, 0, 0, 0, 0))
            assert pump_until(lambda: app.tel.home is not None, 20.0)
            lat0, lon0 = app.tel.home
            m_lat, m_lon = 1 / 111320.0, 1 / (111320.0 * math.cos(math.radians(lat0)))
            first = [_raw(0, 16, lat0, lon0, frame=0), _raw(1, 178, p2=1.5, frame=2),
                     _raw(2, 16, lat0 + 30 * m_lat, lon0, p2=4.0), _raw(3, 19, lat0 + 30 * m_lat, lon0 + 30 * m_lon, 20.0),
                     _raw(4, 21, lat0, lon0), _raw(5, 20)]
            asyncio.run(_upload(fw.serial1, first))
            t_up = clock.wall()
            assert pump_until(lambda: op.guide.mission.total == 5 and op.download.phase == Phase.DONE, 10.0), \
                (op.download, [c.total for _, c in currents[-3:]])
            seen = next(t for t, c in currents if t >= t_up and c.total == 5)
            assert seen - t_up <= 1.0    # MISSION_CURRENT at 2 Hz (asked by the companion): total changed
            plan = op.guide.mission
            assert [(i.seq, i.kind) for i in plan.items] == [(1, Kind.SPEED), (2, Kind.WAYPOINT), (3, Kind.LOITER),
                                                             (5, Kind.RTL)]
            # Rover does not keep NAV_WAYPOINT's param2 (acceptance radius): it comes back 0, so the
            # companion takes its controller's acceptance radius (this project's SITL keeps param2)
            assert op.download.items[2].param2 == 0.0 and plan.items[1].radius_m is None
            assert plan.items[2].hold_s == 20.0
            assert abs(plan.items[1].lat_deg - (lat0 + 30 * m_lat)) < 2e-7
            assert [s.seq for s in plan.skipped] == [4] and "a boat does not land" in plan.skipped[0].why
            # the real firmware's MISSION_CURRENT, as the companion's SITL imitates it: total without
            # home, NOT_STARTED (a mission stored, not run: MANUAL), mission_mode 0
            last = currents[-1][1]
            assert (last.total, last.mission_state, last.mission_mode) == (5, mavlink2.MISSION_STATE_NOT_STARTED, 0)
            # seq 0 comes back as the firmware's home, not the uploader's
            assert abs(op.download.items[0].x * 1e-7 - lat0) < 1e-6 and op.download.items[0].frame == 0
            # a shorter mission uploaded: picked up again
            asyncio.run(_upload(fw.serial1, [_raw(0, 16, lat0, lon0, frame=0), _raw(1, 17, lat0, lon0 + 10 * m_lon)]))
            t_up = clock.wall()
            assert pump_until(lambda: op.guide.mission.total == 1 and op.download.phase == Phase.DONE, 10.0)
            assert clock.wall() - t_up <= 2.0
            assert "companion: mission of 1 items: flying 1, skipping 0" in op.sent_texts
        finally:
            link.close()
