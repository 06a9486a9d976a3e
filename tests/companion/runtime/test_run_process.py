"""The companion process: refusals before arming, logs that tools read, release on SIGTERM."""
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from pymavlink import mavutil

from companion.config.vehicle import VEHICLE_DIR
from tests.sitl.sitl_process import NO_WATCHDOG, SitlProcess
from tests.ports import free_port

pytestmark = pytest.mark.integration
COMPANION = [sys.executable, "-m", "companion.cli", "run"]


def _args(port, tmp_path, *extra):
    return [*COMPANION, "--connect", f"tcp:127.0.0.1:{port}", "--vehicle", str(VEHICLE_DIR / "otter.yaml"),
            "--controller", "touristant_surge_heading", "--clock", "vehicle", "--speedup", "5",
            "--log", str(tmp_path / "log"), "--set-override-timeout", *NO_WATCHDOG, *extra]


def test_refuses_to_start_when_overrides_would_be_dropped(tmp_path):
    with SitlProcess("--param", "SYSID_MYGCS=200", vehicle="otter", endpoints=("tcpin:127.0.0.1:0",)) as s:
        r = subprocess.run(_args(s.tcp_port, tmp_path, "--arm"), capture_output=True, text=True, timeout=60)
        watcher = mavutil.mavlink_connection(f"tcp:127.0.0.1:{s.tcp_port}", source_system=250)
        hb = watcher.wait_heartbeat(timeout=5)
        watcher.close()
    assert r.returncode == 3
    assert "SYSID_MYGCS is 200" in r.stderr and "--sysid 200" in r.stderr
    assert not hb.base_mode & mavutil.mavlink.MAV_MODE_FLAG_SAFETY_ARMED  # refused before arming


def test_a_wrong_controller_key_names_file_key_and_range(tmp_path):
    bad = tmp_path / "ctrl.yaml"
    bad.write_text("name: x\nprofile: surge-heading\nrate_hz: 500\n")
    r = subprocess.run([*COMPANION, "--connect", "tcp:127.0.0.1:1", "--vehicle", str(VEHICLE_DIR / "otter.yaml"),
                        "--controller", str(bad)], capture_output=True, text=True, timeout=30)
    assert r.returncode == 2 and str(bad) in r.stderr and "rate_hz" in r.stderr and "10 .. 200" in r.stderr


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGHUP])   # SIGHUP: the SSH session closed
def test_sigterm_releases_the_overrides_and_logs_are_readable(tmp_path, sig):
    mission = tmp_path / "m.yaml"
    mission.write_text("name: m\nsteps:\n  - {duration_s: 600, surge_m_s: 1.5, heading_deg: 0}\n")
    with SitlProcess(vehicle="otter", speedup=5.0, endpoints=("tcpin:127.0.0.1:0",)) as s:
        watcher = mavutil.mavlink_connection(f"tcp:127.0.0.1:{s.tcp_port}", source_system=250)
        watcher.wait_heartbeat(timeout=5)
        watcher.mav.command_long_send(1, 1, 511, 0, 36, 50_000, 0, 0, 0, 0, 0)  # SERVO_OUTPUT_RAW
        proc = subprocess.Popen(_args(s.tcp_port, tmp_path, "--arm", "--mission", str(mission)),
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        driving = False
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline and not driving:
            m = watcher.recv_match(type="SERVO_OUTPUT_RAW", blocking=True, timeout=1)
            driving = m is not None and m.servo1_raw > 1600
        assert driving, proc.stderr.read() if proc.poll() is not None else "not driving"
        proc.send_signal(sig)
        out, err = proc.communicate(timeout=20)
        texts, outputs = [], []
        t_end = time.monotonic() + 2.0
        while time.monotonic() < t_end:
            m = watcher.recv_match(blocking=True, timeout=0.5)
            if m is None:
                continue
            if m.get_type() == "STATUSTEXT":
                texts.append(m.text)
            elif m.get_type() == "SERVO_OUTPUT_RAW":
                outputs.append((m.servo1_raw, m.servo2_raw))
        watcher.close()
    assert proc.returncode == 0 and f'"stop": "signal {sig.name}"' in out
    assert any(f"companion: stop: signal {sig.name}" in t for t in texts), texts
    assert outputs and outputs[-1] == (1500, 1500)   # released: the receiver's neutral sticks
    tlog = tmp_path / "log" / "latest" / "companion.tlog"
    dump = subprocess.run([sys.executable, str(Path(sys.executable).parent / "mavlogdump.py"), "--types",
                           "HEARTBEAT,RC_CHANNELS_OVERRIDE", str(tlog)], capture_output=True, text=True, timeout=60)
    assert dump.returncode == 0
    assert "RC_CHANNELS_OVERRIDE" in dump.stdout and "type : 18" in dump.stdout and "type : 11" in dump.stdout
    from companion.plot import plot_log
    pngs = plot_log(tmp_path / "log" / "latest" / "companion.csv", tmp_path / "plots")
    assert all(p.stat().st_size > 10_000 for p in pngs)


def _wait_driving(port, timeout_s=30.0, arm=False):
    w = mavutil.mavlink_connection(f"tcp:127.0.0.1:{port}", source_system=250)
    try:
        w.wait_heartbeat(timeout=10)
        if arm:
            w.mav.command_long_send(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0)
        w.mav.command_long_send(1, 1, 511, 0, 36, 50_000, 0, 0, 0, 0, 0)
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            m = w.recv_match(type="SERVO_OUTPUT_RAW", blocking=True, timeout=1)
            if m is not None and m.servo1_raw > 1600:
                return True
        return False
    finally:
        w.close()


def test_autopilot_killed_and_restarted_mid_mission(tmp_path):
    """The companion notices, releases, waits, re-synchronises and drives again once re-armed."""
    port = free_port()
    mission = tmp_path / "m.yaml"
    mission.write_text("name: m\nsteps:\n  - {duration_s: 3000, surge_m_s: 1.5, heading_deg: 0}\n")
    sitl = SitlProcess(vehicle="otter", speedup=5.0, endpoints=(f"tcpin:127.0.0.1:{port}",))
    proc = subprocess.Popen(_args(port, tmp_path, "--arm", "--mission", str(mission), "--log-level", "info"),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert _wait_driving(port)
        sitl.proc.kill()
        sitl.stop()
        time.sleep(2.0)
        sitl = SitlProcess(vehicle="otter", speedup=5.0, endpoints=(f"tcpin:127.0.0.1:{port}",))
        assert _wait_driving(port, arm=True), "the companion did not drive the restarted autopilot"
        assert proc.poll() is None
    finally:
        proc.send_signal(signal.SIGTERM)
        out, err = proc.communicate(timeout=20)
        sitl.stop()
    # attitude goes stale (0.5 s) before the heartbeat times out (1.5 s): either may be first
    assert "safety: stop: attitude stale" in err or "safety: stop: autopilot heartbeat lost" in err
    assert err.index("overrides released") < err.index("autopilot back")
    assert "autopilot back: streams requested again" in err
    assert "resume: faults cleared" in err
