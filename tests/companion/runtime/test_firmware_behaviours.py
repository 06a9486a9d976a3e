"""The companion against the bundled SITL's ArduPilot profiles (no real firmware needed):
the GCS sysid under either name, outputs by function with the exact fix, the ATTITUDE rate
fallback and the loop following it, the wait for the EKF to use GPS, neutral after exit."""
import re
import subprocess
import sys
import time

import pytest
from pymavlink import mavutil

from tests.sitl.sitl_process import NO_WATCHDOG, SitlProcess, gcs_env

pytestmark = pytest.mark.integration
COMPANION = [sys.executable, "-m", "companion.cli", "run"]
SPEEDUP = 10.0
OVERRIDE_1S = ("--param", "RC_OVERRIDE_TIME=1")  # what the companion requires (it refuses longer)


def _controller(tmp_path):
    # a soft surge-heading set for these plumbing tests (the control law is not what they test)
    p = tmp_path / "ctrl.yaml"
    p.write_text("name: motorboat_test\nprofile: surge-heading\nrate_hz: 50\nsource: test\n"
                 "surge: {eta: 0.1, phi: 1.0, boundary: sat, reference_time_constant_s: 2}\n"
                 "yaw_rate: {eta: 0.05, phi: 0.5, boundary: sat}\n"
                 "heading: {gain_per_s: 0.2, max_yaw_rate_deg_s: 5}\n")
    return p


def _mission(tmp_path, duration_s=6.0):
    p = tmp_path / "m.yaml"
    p.write_text(f"name: m\nsteps:\n  - {{duration_s: {duration_s}, surge_m_s: 2.0, heading_deg: here}}\n")
    return p


def _run(port, tmp_path, *extra, timeout=90):
    cmd = [*COMPANION, "--connect", f"tcp:127.0.0.1:{port}", "--vehicle", "motorboat",
           "--controller", str(_controller(tmp_path)), "--clock", "vehicle", "--speedup", str(SPEEDUP),
           "--log-level", "info", "--set-override-timeout", *NO_WATCHDOG, *extra]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env=gcs_env(tmp_path))


@pytest.mark.parametrize("version,name", [("4.6", "SYSID_MYGCS"), ("4.7", "MAV_GCS_SYSID")])
def test_gcs_sysid_read_under_the_name_the_firmware_has(tmp_path, version, name):
    with SitlProcess("--firmware-version", version, "--param", f"{name}=200", *OVERRIDE_1S, vehicle="motorboat",
                     speedup=SPEEDUP, endpoints=("tcpin:127.0.0.1:0",)) as s:
        r = _run(s.tcp_port, tmp_path)
    assert r.returncode == 3, r.stderr
    assert f"autopilot GCS sysid: {name} = 200" in r.stderr
    assert f"autopilot {name} is 200" in r.stderr and f"set {name}=255" in r.stderr and "--sysid 200" in r.stderr
    assert "did not answer" not in r.stderr and "has no parameter" not in r.stderr


def test_output_mismatch_names_the_parameter_to_set(tmp_path):
    with SitlProcess("--firmware-version", "4.7", "--param", "SERVO1_FUNCTION=0", *OVERRIDE_1S, vehicle="motorboat",
                     speedup=SPEEDUP, endpoints=("tcpin:127.0.0.1:0",)) as s:
        r = _run(s.tcp_port, tmp_path)
    assert r.returncode == 3
    assert ("SERVO1_FUNCTION is 0, the vehicle file's rudder needs 26 (GroundSteering): "
            "param set SERVO1_FUNCTION 26") in r.stderr


def test_explicit_rate_the_firmware_denies_is_refused_with_the_fix(tmp_path):
    with SitlProcess("--firmware-version", "4.7", *OVERRIDE_1S, vehicle="motorboat", speedup=SPEEDUP,
                     endpoints=("tcpin:127.0.0.1:0",)) as s:
        r = _run(s.tcp_port, tmp_path, "--rate", "50")
    assert r.returncode == 3
    assert "denied ATTITUDE at --rate 50 Hz (fastest accepted 40 Hz): run with --rate 40" in r.stderr
    assert "set SCHED_LOOP_RATE to at least 62.5" in r.stderr


def test_motorboat_on_47_follows_40_hz_waits_for_the_ekf_drives_and_ends_neutral(tmp_path):
    with SitlProcess("--firmware-version", "4.7", *OVERRIDE_1S, vehicle="motorboat", speedup=SPEEDUP,
                     endpoints=("tcpin:127.0.0.1:0",)) as s:
        watcher = mavutil.mavlink_connection(f"tcp:127.0.0.1:{s.tcp_port}", source_system=250)
        watcher.wait_heartbeat(timeout=5)
        watcher.mav.command_long_send(1, 1, 511, 0, 36, 40_000, 0, 0, 0, 0, 0)  # SERVO_OUTPUT_RAW 25 Hz
        proc = subprocess.Popen([*COMPANION, "--connect", f"tcp:127.0.0.1:{s.tcp_port}", "--vehicle", "motorboat",
                                 "--controller", str(_controller(tmp_path)), "--clock", "vehicle", "--speedup",
                                 str(SPEEDUP), "--arm", "--mission", str(_mission(tmp_path)), "--log",
                                 str(tmp_path / "log"), "--log-level", "info", "--set-override-timeout", *NO_WATCHDOG],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=gcs_env(tmp_path))
        servo: list[tuple[float, int, int]] = []   # (autopilot s, servo1, servo3)
        exit_fw_s = None
        last_fw_s = 0.0
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            m = watcher.recv_match(type="SERVO_OUTPUT_RAW", blocking=True, timeout=0.2)
            if m is not None:
                last_fw_s = m.time_usec / 1e6
                servo.append((last_fw_s, m.servo1_raw, m.servo3_raw))
            if exit_fw_s is None and proc.poll() is not None:
                exit_fw_s = last_fw_s
            if exit_fw_s is not None and last_fw_s > exit_fw_s + 4.0:  # well past RC_OVERRIDE_TIME
                break
        out, err = proc.communicate(timeout=10)
        watcher.close()
    assert proc.returncode == 0 and '"stop": "mission complete"' in out, err
    assert "MAV_GCS_SYSID = 255" in err
    assert "rudder -> SERVO1 (GroundSteering), throttle -> SERVO3 (Throttle)" in err
    assert "ATTITUDE at 50 Hz denied, 40 Hz accepted: the control loop runs at 40 Hz" in err
    served = float(re.search(r"ATTITUDE served at ([\d.]+) Hz", err).group(1))
    assert 36.0 <= served <= 44.0
    assert float(re.search(r"navigation ready after ([\d.]+) s", err).group(1)) > 5.0   # it did wait
    first_drive_s = min(ts for ts, s1, s3 in servo if s3 != 1500)
    assert first_drive_s >= 35.0   # not before the 4.7 profile's EKF uses GPS (35 s after the first fix)
    rows = (tmp_path / "log" / "latest" / "companion.csv").read_text().splitlines()
    t = [float(r.split(",")[0]) for r in rows[1:]]
    periods = sorted(b - a for a, b in zip(t, t[1:]))
    assert periods[len(periods) // 2] == pytest.approx(0.025, abs=0.002)   # the loop runs at 40 Hz
    assert max(s3 for _, _, s3 in servo) > 1550      # the throttle on SERVO3 moved while commanding
    assert exit_fw_s is not None
    after = [(ts, s1, s3) for ts, s1, s3 in servo if ts >= exit_fw_s + 0.5]
    assert after and all((s1, s3) == (1500, 1500) for _, s1, s3 in after)


def test_no_gps_the_wait_is_bounded_and_says_why(tmp_path):
    """Without a fix the EKF never uses GPS: the companion refuses after its bounded wait (120 s of
    autopilot time, 12 s here at 10x), naming both reasons, and never arms."""
    with SitlProcess("--firmware-version", "4.7", "--param", "SIM_GPS_DISABLE=1", *OVERRIDE_1S,
                     vehicle="motorboat", speedup=SPEEDUP, endpoints=("tcpin:127.0.0.1:0",)) as s:
        t0 = time.monotonic()
        r = _run(s.tcp_port, tmp_path, "--arm", "--mission", str(_mission(tmp_path)))
        wall_s = time.monotonic() - t0
        watcher = mavutil.mavlink_connection(f"tcp:127.0.0.1:{s.tcp_port}", source_system=250)
        hb = watcher.wait_heartbeat(timeout=5)
        watcher.close()
    assert r.returncode == 3, r.stderr
    msg = re.search(r"refusing to start: (.*)", r.stderr).group(1)
    assert msg.startswith("navigation not ready after 12") and "GPS fix 1 (needs 3D, 3)" in msg
    assert "EKF not using GPS (EKF_STATUS_REPORT flags 0xa7)" in msg and "wait for a 3D fix" in msg
    assert wall_s < 30.0
    assert not hb.base_mode & mavutil.mavlink.MAV_MODE_FLAG_SAFETY_ARMED
