"""The companion driven from a ground station, on simulated time (``sim_world``): the autopilot's
mission downloaded and flown in wind and waves, an upload mid-mission picked up, go-to and hold
from the map, speed changes, and what the operator sees (whole STATUSTEXT, the companion's
heartbeat, NAMED_VALUE_FLOAT, MISSION_CURRENT / MISSION_ITEM_REACHED)."""
import itertools
import math
from dataclasses import replace

import numpy as np
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from companion.config.live_params import table
from companion.statustext import Reassembly
from sitl.autopilot.mission import MissionItem
from sitl.environment import EnvironmentConfig
from tests.companion.sim_world import MemoryGcs, SimWorld

LAT0, LON0 = 35.0, 139.8           # the SITL's home
M_LAT = 1 / 111320.0
M_LON = 1 / (111320.0 * math.cos(math.radians(LAT0)))
TICK_S = 0.02
WAIT = [{"name": "wait", "duration_s": 1e5, "hold": "here", "heading_deg": "here"}]


def _item(seq, cmd, n=0.0, e=0.0, p1=0.0, p2=0.0, frame=6, at_origin=False):
    lat, lon = (LAT0 + n * M_LAT, LON0 + e * M_LON) if (n or e or at_origin) else (0.0, 0.0)
    return MissionItem(seq, frame, cmd, 0, 1, p1, p2, 0.0, 0.0, int(round(lat * 1e7)), int(round(lon * 1e7)), 0.0)


def _world(**kw):
    env = EnvironmentConfig(wind_speed_m_s=5.0, wind_from_deg=30.0, wave_hs_m=0.2)
    return SimWorld(vehicle="mu_asv", controller="mu_asv_station", environment=env, seed=3, steps=WAIT,
                    params={"RC_OVERRIDE_TIME": 1}, **kw)


def _cross_track(records, seq):
    return np.array([abs(r.setpoint.cross_track_m) for r in records
                     if r.setpoint is not None and r.setpoint.step_index == seq and r.setpoint.cross_track_m is not None])


def test_the_autopilots_mission_is_flown_in_wind_and_waves_and_reported_as_ardupilot_does():
    gcs = MemoryGcs()
    w = _world(mission_source="autopilot", gcs=gcs)
    w.ap.mission.replace_all([_item(0, 16), _item(1, 178, p2=1.0, frame=2), _item(2, 16, 20.0, 0.0, p2=2.0),
                              _item(3, 19, 20.0, 20.0, p1=20.0), _item(4, 16, 0.0, 20.0), _item(5, 21),
                              _item(6, 20)])
    w.run(140.0)
    op = w.app.operator
    assert op.reached == [2, 3, 4, 6]
    assert "companion: skipped #5 LAND: a boat does not land" in op.sent_texts
    # legs: line of sight keeps the boat on the line in 5 m/s wind and 0.2 m waves
    xt = np.concatenate([_cross_track(w.records, s) for s in (2, 4, 6)])
    assert np.percentile(xt, 95) < 2.5, np.percentile(xt, 95)     # 2.1 m
    # the loiter: 20 s on station (from arrival to the next leg), within a tick
    arrive = w.first(lambda r: r.setpoint is not None and r.setpoint.step_index == 3
                     and r.setpoint.hold_north_m is not None, 0.0).t_s
    leave = w.first(lambda r: r.setpoint is not None and r.setpoint.step_index == 4, arrive).t_s
    assert abs((leave - arrive) - 20.0) <= TICK_S + 1e-6
    on_station = [math.hypot(r.nav.north_m - r.setpoint.hold_north_m, r.nav.east_m - r.setpoint.hold_east_m)
                  for r in w.records if arrive <= r.t_s < leave]
    assert max(on_station) < 4.0
    # what the ground station saw: ArduPilot's progress messages from the companion's component
    reached = [m.seq for m in gcs.of_type("MISSION_ITEM_REACHED", 191)]
    assert reached == [2, 3, 4, 6]
    # the autopilot's MISSION_CURRENT (compid 1) carries the companion's progress on the way to the GCS
    current = [m for m in gcs.of_type("MISSION_CURRENT", 1) if m.mission_mode == 1]
    assert current and {m.total for m in current} == {6}
    assert {m.mission_state for m in current} == {mavlink2.MISSION_STATE_ACTIVE}
    seqs = [m.seq for m in current]
    assert [s for i, s in enumerate(seqs) if i == 0 or s != seqs[i - 1]] == [2, 3, 4, 6]
    r = Reassembly()
    texts = [t for m in gcs.of_type("STATUSTEXT", 191) if (t := r.add(m.get_srcSystem(), m.id, m.chunk_seq, m.text.encode()))]
    assert "Reached waypoint #2" in texts and "Reached waypoint #3. Loiter for 20 seconds" in texts
    assert "companion: mission of 6 items: flying 5, skipping 1" in texts
    beats = gcs.of_type("HEARTBEAT", 191)
    assert beats and {(b.type, b.autopilot, b.get_srcSystem()) for b in beats} == {
        (mavlink2.MAV_TYPE_ONBOARD_CONTROLLER, mavlink2.MAV_AUTOPILOT_INVALID, 1)}
    assert beats[-1].system_status == mavlink2.MAV_STATE_ACTIVE
    assert 0.9 * 140 <= len(beats) <= 1.1 * 150
    values = gcs.of_type("NAMED_VALUE_FLOAT", 191)
    names = {v.name for v in values}
    assert {"along_s", "lat_s", "along_d", "lat_d", "hdg_sp_deg", "xtrack_m", "hold_err_m"} <= names
    assert all(len(n) <= 10 for n in names)
    times = sorted({v.time_boot_ms for v in values if v.name == "hdg_sp_deg"})
    assert abs(np.median(np.diff(times)) - 250) <= 20      # 4 Hz


def test_an_upload_mid_mission_is_picked_up_within_two_seconds():
    w = _world(mission_source="autopilot")
    w.ap.mission.replace_all([_item(0, 16), _item(1, 16, 40.0, 0.0), _item(2, 17, 40.0, 0.0)])
    t_up = 20.0
    w.at(t_up, lambda: w.ap.mission.replace_all([_item(0, 16), _item(1, 16, 0.0, 30.0), _item(2, 16, 30.0, 30.0),
                                                 _item(3, 17, 30.0, 30.0)]))
    t_clear = 45.0
    w.at(t_clear, w.ap.mission.clear)        # the operator clears it: the companion holds where it is
    w.run(60.0)
    cleared = w.first(lambda r: r.setpoint is not None and r.setpoint.step_name == "mission end: holding", t_clear)
    assert cleared.t_s - t_clear <= 2.0 and w.app.operator.guide.mission.total == 0
    assert math.hypot(cleared.setpoint.hold_north_m - cleared.nav.north_m,
                      cleared.setpoint.hold_east_m - cleared.nav.east_m) < 0.01
    picked = w.first(lambda r: r.setpoint is not None and r.setpoint.step_name == "WAYPOINT #1"
                     and r.setpoint.heading_rad is not None and math.cos(r.setpoint.heading_rad) < 0.7, t_up)
    assert picked.t_s - t_up <= 2.0


def test_go_to_from_the_map_then_hold_speed_and_pause_with_acks():
    gcs = MemoryGcs()
    w = _world(gcs=gcs)   # the YAML mission (holding here) until the operator clicks
    target_n, target_e, speed = 25.0, -10.0, 0.8

    def reposition():
        gcs.send(gcs.mav.command_int_encode(1, 1, mavlink2.MAV_FRAME_GLOBAL_INT, mavlink2.MAV_CMD_DO_REPOSITION,
                                            0, 0, speed, 1, 0, float("nan"), int(round((LAT0 + target_n * M_LAT) * 1e7)),
                                            int(round((LON0 + target_e * M_LON) * 1e7)), 0.0))
    t_click = 10.0
    w.at(t_click, reposition)
    # MAVSDK's offboard / older goto: a position target to the autopilot, taken while in command
    w.at(66.0, lambda: gcs.send(gcs.mav.set_position_target_global_int_encode(
        0, 1, 1, mavlink2.MAV_FRAME_GLOBAL_INT, 0b0000111111111000, int(round((LAT0 + 28.0 * M_LAT) * 1e7)),
        int(round((LON0 - 10.0 * M_LON) * 1e7)), 0.0, 0, 0, 0, 0, 0, 0, 0, 0)))
    w.at(70.0, lambda: gcs.send(gcs.mav.command_long_encode(1, 191, mavlink2.MAV_CMD_DO_CHANGE_SPEED, 0,
                                                            1, 25.0, -1, 0, 0, 0, 0)))       # out of range
    w.at(71.0, lambda: gcs.send(gcs.mav.command_long_encode(1, 191, mavlink2.MAV_CMD_DO_PAUSE_CONTINUE, 0,
                                                            0, 0, 0, 0, 0, 0, 0)))
    w.run(80.0)
    acks = [(a.command, a.result, a.get_srcComponent()) for a in gcs.of_type("COMMAND_ACK")]
    assert acks == [(mavlink2.MAV_CMD_DO_REPOSITION, mavlink2.MAV_RESULT_ACCEPTED, 1),
                    (mavlink2.MAV_CMD_DO_CHANGE_SPEED, mavlink2.MAV_RESULT_DENIED, 191),
                    (mavlink2.MAV_CMD_DO_PAUSE_CONTINUE, mavlink2.MAV_RESULT_ACCEPTED, 191)]
    # inside the acceptance radius (3 m) within the time the distance and speed allow, plus 50 %
    # for starting, turning and arriving slowly (the last 8 m at distance / 8 s)
    dist = math.hypot(target_n, target_e)
    budget_s = 1.5 * (dist / speed) + 8.0
    inside = w.first(lambda r: math.hypot(r.nav.north_m - target_n, r.nav.east_m - target_e) < 3.0, t_click)
    assert inside.t_s - t_click <= budget_s, (inside.t_s - t_click, budget_s)
    assert w.records[int(65 / TICK_S)].setpoint.step_name == "go to"
    # the position target moved the go-to point 3 m north: the next tick steers for it
    r = w.first(lambda r: r.setpoint.surge_m_s is not None, 66.0)
    bearing = math.atan2(-10.0 - r.nav.east_m, 28.0 - r.nav.north_m)
    assert r.t_s - 66.0 <= 2 * TICK_S and r.setpoint.step_name == "go to"
    assert abs(math.remainder(r.setpoint.heading_rad - bearing, math.tau)) < math.radians(1.0)
    assert "companion: SET_POSITION_TARGET_GLOBAL_INT: going to 35.000251,139.799890 and holding there" \
        in w.app.operator.sent_texts
    assert w.records[-1].setpoint.step_name == "hold"
    assert "companion: speed 25 m/s refused: allowed 0 .. 20 m/s" in w.app.operator.sent_texts


def test_live_parameters_on_the_companions_component_validated_and_written_back(tmp_path):
    from companion.config.controller import load_controller
    gcs = MemoryGcs()
    w = _world(gcs=gcs)
    w.app.operator.params_out = tmp_path / "live.yaml"
    send = gcs.send
    w.at(5.0, lambda: send(gcs.mav.param_request_list_encode(1, 191)))
    w.at(6.0, lambda: send(gcs.mav.param_set_encode(1, 191, b"ALONG_S11", 12.5, mavlink2.MAV_PARAM_TYPE_REAL32)))
    w.at(7.0, lambda: send(gcs.mav.param_set_encode(1, 191, b"ALONG_S11", 1e5, mavlink2.MAV_PARAM_TYPE_REAL32)))
    w.at(8.0, lambda: send(gcs.mav.param_request_read_encode(1, 191, b"GUID_ACC_RAD", -1)))
    w.at(9.0, lambda: send(gcs.mav.command_long_encode(1, 191, mavlink2.MAV_CMD_PREFLIGHT_STORAGE, 0,
                                                       1, 0, 0, 0, 0, 0, 0)))
    w.at(9.5, lambda: send(gcs.mav.param_request_list_encode(1, 0)))    # QGC's: every component answers
    w.run(12.0)
    after = [m for m in gcs.received if m.get_type() == "PARAM_VALUE"]
    ours = [v for v in after if v.get_srcComponent() == 191]
    autopilot = [v for v in after if v.get_srcComponent() == 1]
    n = len(table(w.app.cfg))      # every live gain of the file (64 for mu_asv_station)
    assert len(ours) == n + n + 3 and autopilot and autopilot[0].param_count > 100
    values = gcs.of_type("PARAM_VALUE", 191)[:n + 3]
    listed = [v for v in values if v.param_id != "ALONG_S11" or v.param_value == 14.0]
    count = listed[0].param_count
    assert count == n and sorted(v.param_index for v in listed[:count]) == list(range(count))
    assert {v.param_id: v.param_value for v in listed[:count]}["SURGE_ETA"] == np.float32(0.05)
    sets = [v for v in values if v.param_id == "ALONG_S11"][1:]
    assert [v.param_value for v in sets] == [12.5, 12.5]          # set, then refused: still 12.5
    assert w.app.cfg.station.along.s11 == 12.5 and w.app.pipeline.cfg.station.along.s11 == 12.5
    assert "companion: ALONG_S11 100000 refused: 100000.0 is out of range; allowed 1e-06 .. 10000" \
        in w.app.operator.sent_texts
    assert [(v.param_id, v.param_value) for v in values if v.param_id == "GUID_ACC_RAD"] == [("GUID_ACC_RAD", 3.0)] * 2
    acks = [(a.command, a.result) for a in gcs.of_type("COMMAND_ACK")]
    assert acks == [(mavlink2.MAV_CMD_PREFLIGHT_STORAGE, mavlink2.MAV_RESULT_ACCEPTED)]
    back = load_controller(tmp_path / "live.yaml")      # the file reads back as the live gains
    assert replace(back, source="") == replace(w.app.cfg, source="")
    assert back.source.endswith("Written by the companion from the live parameters (MAV_CMD_PREFLIGHT_STORAGE).")


def _engage_controller(tmp_path, source: str):
    import yaml
    from companion.config.controller import CONTROLLER_DIR
    data = yaml.safe_load((CONTROLLER_DIR / "mu_asv_station.yaml").read_text())
    data["engage"] = {"source": source, "rc_channel": 7}
    path = tmp_path / f"engage_{source}.yaml"
    path.write_text(yaml.safe_dump(data))
    return str(path)


def test_the_rc_switch_engages_and_disengages_within_two_ticks_bumpless(tmp_path):
    from companion.safety import Action
    from companion.runtime.startup import STREAMS_HZ
    rc_period_s = 1.0 / STREAMS_HZ["RC_CHANNELS"]
    w = SimWorld(vehicle="mu_asv", controller=_engage_controller(tmp_path, "rc"), steps=WAIT,
                 params={"RC_OVERRIDE_TIME": 1, "SIM_RC7": 1000})
    t_on, t_off = 10.0, 30.0
    w.at(t_on, lambda: w.ap.params.set("SIM_RC7", 1900))
    w.at(t_off, lambda: w.ap.params.set("SIM_RC7", 1000))
    w.run(35.0)
    before = [r for r in w.records if r.t_s < t_on]
    assert before and {r.action for r in before} == {Action.IDLE}      # never engaged: nothing sent
    on = w.first(lambda r: r.action == Action.COMMAND, t_on)
    # RC_CHANNELS comes at 10 Hz: the companion acts on the tick after the one that read the flip
    assert on.t_s - t_on <= rc_period_s + 2 * TICK_S, on.t_s - t_on
    off = w.first(lambda r: r.action != Action.COMMAND, t_off)
    assert off.action == Action.RELEASE and off.t_s - t_off <= rc_period_s + 2 * TICK_S
    # bumpless: from the autopilot's neutral outputs at most the slew (10 us) per tick
    commanded = [r.pwm for r in w.records if on.t_s <= r.t_s < t_off]
    steps = np.abs(np.diff(np.array([(1500.0,) * len(commanded[0])] + commanded), axis=0))
    assert steps[: int(2.0 / TICK_S)].max() <= 10.0 + 1e-9
    assert "companion: engaged (RC7 1900 us)" in w.app.operator.sent_texts
    assert "companion: disengaged (RC7 1000 us)" in w.app.operator.sent_texts
    # after the release the autopilot's outputs are the receiver's again (neutral sticks)
    assert w.first_output(lambda o: all(v == 1500 for v in o[:2]), off.t_s) - off.t_s <= 0.1


def test_engage_by_command_to_the_companions_component(tmp_path):
    from companion.safety import Action
    gcs = MemoryGcs()
    w = SimWorld(vehicle="mu_asv", controller=_engage_controller(tmp_path, "command"), steps=WAIT,
                 params={"RC_OVERRIDE_TIME": 1}, gcs=gcs)
    arm = lambda on: gcs.send(gcs.mav.command_long_encode(1, 191, mavlink2.MAV_CMD_COMPONENT_ARM_DISARM, 0,  # noqa: E731
                                                          on, 0, 0, 0, 0, 0, 0))
    w.at(8.0, lambda: arm(1))
    w.at(20.0, lambda: arm(0))
    w.run(25.0)
    on = w.first(lambda r: r.action == Action.COMMAND, 0.0)
    off = w.first(lambda r: r.action != Action.COMMAND, on.t_s)
    assert 8.0 < on.t_s <= 8.0 + 2 * TICK_S and 20.0 < off.t_s <= 20.0 + 2 * TICK_S
    assert [(a.command, a.result) for a in gcs.of_type("COMMAND_ACK")] == \
        [(mavlink2.MAV_CMD_COMPONENT_ARM_DISARM, mavlink2.MAV_RESULT_ACCEPTED)] * 2
    # the companion's heartbeat says whether it is in command
    states = [b.system_status for b in gcs.of_type("HEARTBEAT", 191)]   # 1 Hz
    runs = [(k, len(list(g))) for k, g in itertools.groupby(states)]
    assert [k for k, _ in runs] == [mavlink2.MAV_STATE_STANDBY, mavlink2.MAV_STATE_ACTIVE, mavlink2.MAV_STATE_STANDBY]
    assert 11 <= runs[1][1] <= 13          # in command from 8 s to 20 s
