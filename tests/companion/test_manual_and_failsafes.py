"""Issue acceptance for the manual override and the failsafes, end to end against the SITL."""
import os
import signal
import struct
import subprocess
import sys
import time

import numpy as np
import pytest
import yaml
from pymavlink import mavutil

from companion.config.vehicle import VEHICLE_DIR
from companion.plot import read_log
from tests.ports import free_udp_port
from tests.sitl.sitl_process import NO_WATCHDOG, SitlProcess

pytestmark = [pytest.mark.integration, pytest.mark.slow]
JS = struct.Struct("<IhBB")


def _companion(url, tmp_path, *extra, vehicle="otter.yaml", controller="touristant_surge_heading", mission=None,
               speedup=1.0):
    mission = mission or _mission(tmp_path, [{"name": "run", "duration_s": 600, "surge_m_s": 1.0, "heading_deg": 0}])
    clock = ["--clock", "vehicle", "--speedup", str(speedup)] if speedup != 1.0 else []
    return subprocess.Popen([sys.executable, "-m", "companion.cli", "run", "--connect", url,
                             "--vehicle", str(VEHICLE_DIR / vehicle), "--controller", controller,
                             "--mission", str(mission), "--arm", "--log", str(tmp_path / "log"),
                             "--log-level", "info", "--set-override-timeout", *clock,
                             # the loop's watchdog is not under test here: a stall of this shared
                             # machine must not release the outputs mid-test (3 periods = 60 ms)
                             *NO_WATCHDOG, *extra],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _mission(tmp_path, steps):
    p = tmp_path / "mission.yaml"
    p.write_text(yaml.safe_dump({"name": "m", "steps": steps}))
    return p


def _log(tmp_path):
    return read_log(tmp_path / "log" / "latest" / "companion.csv")


def _wait_for(pred, timeout_s=30.0, what="condition"):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        try:
            if pred():
                return
        except (FileNotFoundError, KeyError, IndexError, ValueError):
            pass
        time.sleep(0.05)
    raise AssertionError(f"timed out waiting for {what}")


def _active(tmp_path):
    c = _log(tmp_path)
    return len(c["safety"]) > 20 and c["safety"][-1] == "active"


def _stop(proc):
    if proc.poll() is None:
        proc.send_signal(signal.SIGTERM)
    return proc.communicate(timeout=20)


def _pwm_jumps_after(c, t_switch_wall, window_s=1.9):
    """Largest per-tick PWM change from the last MANUAL tick through the AUTO ticks of the transfer (2 s)."""
    cols = [k for k in c if k.startswith("pwm_")]
    idx = np.where((c["wall_s"] >= t_switch_wall) & (c["wall_s"] < t_switch_wall + window_s)
                   & (c["control"] == "AUTO"))[0]
    assert len(idx) > 10
    rows = np.concatenate(([idx[0] - 1], idx))
    p = np.array([c[k][rows].astype(float) for k in cols]).T
    return float(np.max(np.abs(np.diff(p, axis=0))))


def test_joystick_fifo_takeover_and_bumpless_return(tmp_path):
    fifo = tmp_path / "js0"
    os.mkfifo(fifo)
    cfg = tmp_path / "joy.yaml"
    cfg.write_text(yaml.safe_dump({"name": "fifo", "source": "linux", "device": str(fifo), "timeout_s": 0.5,
                                   "transfer_slew_us_per_tick": 10.0,
                                   "axes": {"surge": {"axis": 1, "invert": True}, "yaw": {"axis": 3}},
                                   "buttons": {"toggle_mode": 0}}))
    w = os.open(fifo, os.O_RDWR | os.O_NONBLOCK)
    with SitlProcess(vehicle="otter", endpoints=("tcpin:127.0.0.1:0",)) as sitl:
        proc = _companion(f"tcp:127.0.0.1:{sitl.tcp_port}", tmp_path, "--joystick", str(cfg))
        try:
            _wait_for(lambda: _active(tmp_path), what="the companion commanding")
            time.sleep(3.0)
            os.write(w, JS.pack(0, -16000, 2, 1))          # half stick ahead
            t_press = time.time()
            os.write(w, JS.pack(0, 1, 1, 0) + JS.pack(0, 0, 1, 0))  # press + release toggle
            _wait_for(lambda: "MANUAL" in list(_log(tmp_path)["control"]), 5, "MANUAL")
            c = _log(tmp_path)
            first_manual = c["wall_s"][list(c["control"]).index("MANUAL")]
            latency = first_manual - t_press
            time.sleep(3.0)
            t_back = time.time()
            os.write(w, JS.pack(0, 1, 1, 0) + JS.pack(0, 0, 1, 0))
            time.sleep(3.0)
            c = _log(tmp_path)
            jump = _pwm_jumps_after(c, t_back)
            manual_rows = c["control"] == "MANUAL"
            manual_pwm = c["pwm_left_propeller"][manual_rows].astype(float)
            os.write(w, JS.pack(0, 1, 1, 0) + JS.pack(0, 0, 1, 0))    # MANUAL again, then unplug
            time.sleep(1.0)
            os.close(w)
            w = None
            t_unplug = time.time()
            _wait_for(lambda: "stop: joystick lost" in open(tmp_path / "log" / "latest" / "companion.csv").read() or
                      _log(tmp_path)["safety"][-1] in ("neutral", "released"), 5, "neutral after unplug")
            c = _log(tmp_path)
            after = c["wall_s"] > t_unplug
            neutral_at = c["wall_s"][after & np.isin(c["safety"], ["neutral", "released"])][0]
        finally:
            if w is not None:
                os.close(w)
            out, err = _stop(proc)
    print(f"takeover latency {latency * 1000:.1f} ms, max PWM step after AUTO {jump:.1f} us, "
          f"neutral {1000 * (neutral_at - t_unplug):.0f} ms after unplug")
    # smoke-test bounds (a second job on this machine stalls the loop): the exact figures, a tick
    # and the lapse to the tick, are test_simulated_time.py's (MANUAL_CONTROL sticks)
    assert latency <= 0.25
    assert np.median(manual_pwm[-50:]) > 1600           # the stick drove the thrusters
    assert jump <= 10.0 + 1e-6                          # bumpless: bounded by the transfer slew
    assert neutral_at - t_unplug <= 0.5
    assert "safety: stop: joystick lost" in err


def test_ground_station_manual_control_through_the_companion(tmp_path):
    cfg = tmp_path / "qgc.yaml"
    cfg.write_text(yaml.safe_dump({"name": "qgc", "source": "mavlink", "trusted_sysids": [255], "timeout_s": 0.5,
                                   "axes": {"surge": {"axis": 0}, "yaw": {"axis": 3}},
                                   "buttons": {"toggle_mode": 0}}))
    gcs_port = free_udp_port()
    with SitlProcess(vehicle="otter", endpoints=("tcpin:127.0.0.1:0",)) as sitl:
        proc = _companion(f"tcp:127.0.0.1:{sitl.tcp_port}", tmp_path, "--joystick", str(cfg),
                          "--gcs", f"udpin:127.0.0.1:{gcs_port}")
        gcs = mavutil.mavlink_connection(f"udpout:127.0.0.1:{gcs_port}", source_system=255, source_component=190)
        stranger = mavutil.mavlink_connection(f"udpout:127.0.0.1:{gcs_port}", source_system=77, source_component=190)
        try:
            _wait_for(lambda: _active(tmp_path), what="the companion commanding")
            gcs.mav.heartbeat_send(6, 8, 0, 0, 0)
            hb = gcs.recv_match(type="HEARTBEAT", blocking=True, timeout=5)
            while hb is not None and hb.get_srcComponent() != 1:
                hb = gcs.recv_match(type="HEARTBEAT", blocking=True, timeout=5)
            assert hb is not None and hb.type == 11       # the autopilot, seen through the companion
            for _ in range(10):                           # an untrusted system presses toggle: ignored
                stranger.mav.manual_control_send(1, 800, 0, 500, 0, 1)
                time.sleep(0.04)
            time.sleep(0.3)
            assert "MANUAL" not in list(_log(tmp_path)["control"])
            t_press = None
            for k in range(75):                           # QGC-style: 25 Hz
                buttons = 1 if 5 <= k < 8 else 0
                gcs.mav.manual_control_send(1, 600, 0, 500, 0, buttons)
                if buttons and t_press is None:
                    t_press = time.time()
                time.sleep(0.04)
            c = _log(tmp_path)
            first_manual = c["wall_s"][list(c["control"]).index("MANUAL")]
            manual_pwm = c["pwm_left_propeller"][c["control"] == "MANUAL"].astype(float)
            time.sleep(1.0)                               # the GCS falls silent: neutral
            c = _log(tmp_path)
        finally:
            gcs.close()
            stranger.close()
            out, err = _stop(proc)
    print(f"MANUAL_CONTROL takeover latency {1000 * (first_manual - t_press):.1f} ms")
    assert first_manual - t_press <= 0.25   # a smoke test: one tick exactly in test_simulated_time.py
    assert np.median(manual_pwm[-20:]) > 1600
    assert "safety: stop: joystick lost" in err


# the link drop, release and resume, and holding station over a lossy, late radio:
# test_simulated_time.py (exact latencies on simulated time)


def test_signing_unsigned_overrides_move_nothing_signed_companion_drives(tmp_path):
    key_file = tmp_path / "key"
    key_file.write_text("correct horse battery staple\n")
    from companion.config.signing import signing_key_from_file
    key = signing_key_from_file(key_file)
    with SitlProcess("--signing-key", str(key_file), vehicle="otter", endpoints=("tcpin:127.0.0.1:0",)) as sitl:
        watcher = mavutil.mavlink_connection(f"tcp:127.0.0.1:{sitl.tcp_port}", source_system=250)
        watcher.setup_signing(key, sign_outgoing=True)
        watcher.wait_heartbeat(timeout=5)
        watcher.mav.command_long_send(1, 1, 511, 0, 36, 50_000, 0, 0, 0, 0, 0)
        intruder = mavutil.mavlink_connection(f"tcp:127.0.0.1:{sitl.tcp_port}", source_system=255)
        intruder.wait_heartbeat(timeout=5)
        for _ in range(20):   # unsigned: force-arm, then full throttle
            intruder.mav.command_long_send(1, 1, 400, 0, 1, 2989, 0, 0, 0, 0, 0)
            intruder.mav.rc_channels_override_send(1, 1, 65535, 65535, 1900, 65535, 65535, 65535, 65535, 65535)
            time.sleep(0.05)
        hb = watcher.recv_match(type="HEARTBEAT", blocking=True, timeout=3)
        while hb.get_srcComponent() != 1:
            hb = watcher.recv_match(type="HEARTBEAT", blocking=True, timeout=3)
        outs = []
        for _ in range(40):
            m = watcher.recv_match(type="SERVO_OUTPUT_RAW", blocking=True, timeout=0.5)
            if m is not None:
                outs.append(m.servo1_raw)
            if len(outs) >= 10:
                break
        assert not hb.base_mode & mavutil.mavlink.MAV_MODE_FLAG_SAFETY_ARMED
        assert outs and all(o == 1500 for o in outs)
        intruder.close()
        proc = _companion(f"tcp:127.0.0.1:{sitl.tcp_port}", tmp_path, "--signing-key", str(key_file))
        try:
            driving = False
            deadline = time.monotonic() + 30
            while time.monotonic() < deadline and not driving:
                m = watcher.recv_match(type="SERVO_OUTPUT_RAW", blocking=True, timeout=1)
                # off neutral, not a peak: at 1 m/s the port thruster holds ~1590 us (above 1600 only
                # in the first second, which a loaded machine's 20 Hz SERVO_OUTPUT_RAW can miss)
                driving = m is not None and m.servo1_raw > 1540
        finally:
            out, err = _stop(proc)
            watcher.close()
    assert driving, err


def test_pilot_switch_outranks_the_companion(tmp_path):
    with SitlProcess(vehicle="otter", endpoints=("tcpin:127.0.0.1:0",)) as sitl:
        proc = _companion(f"tcp:127.0.0.1:{sitl.tcp_port}", tmp_path, "--pilot-channel", "6", "--resume", "hold")
        pilot = mavutil.mavlink_connection(f"tcp:127.0.0.1:{sitl.tcp_port}", source_system=250)
        try:
            pilot.wait_heartbeat(timeout=5)
            _wait_for(lambda: _active(tmp_path), what="the companion commanding")
            time.sleep(1.0)
            t_switch = time.time()
            pilot.mav.param_set_send(1, 1, b"SIM_RC6", 2000, mavutil.mavlink.MAV_PARAM_TYPE_INT16)
            _wait_for(lambda: _log(tmp_path)["safety"][-1] == "released", 5, "release")
            c = _log(tmp_path)
            released = c["wall_s"][(c["wall_s"] > t_switch) & (c["safety"] == "released")][0]
            pilot.mav.param_set_send(1, 1, b"SIM_RC6", 1000, mavutil.mavlink.MAV_PARAM_TYPE_INT16)
            time.sleep(3.0)
            c = _log(tmp_path)
        finally:
            pilot.close()
            out, err = _stop(proc)
    print(f"released {1000 * (released - t_switch):.0f} ms after the pilot's switch")
    assert released - t_switch <= 1.0    # a smoke test: the exact figure (RC_CHANNELS at 10 Hz + one tick)
    #                                      is test_simulated_time.py's
    assert "pilot has taken over (RC6 2000 us)" in err
    assert c["safety"][-1] == "released"  # --resume hold: it stays out of the way
