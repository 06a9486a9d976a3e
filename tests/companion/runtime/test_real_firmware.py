"""The companion against the REAL ArduPilot Rover firmware (``../shared/ardupilot``, motorboat model).

Skipped with the reason when that folder is absent (a user's fresh clone); CI has it.  Each
test starts its own firmware instance (-I 5..9, TCP 5760+10N) in a temporary working folder
and stops it by its PID.  The firmware ships RC_OVERRIDE_TIME 3 s, which the companion refuses;
``--set-override-timeout`` sets 1 s first.  The neutral within 0.5 s after SIGTERM is still the
companion's release, not the timeout.
"""
from __future__ import annotations

import os
import re
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest
from pymavlink import mavutil

from tests.sitl.sitl_process import gcs_env

REPO = Path(__file__).resolve().parents[3]


def _ardupilot_dir() -> Path | None:
    for d in (REPO.parent / "shared" / "ardupilot", Path("/work/shared/ardupilot")):
        if (d / "run-sitl").is_file():
            return d
    return None


ARDUPILOT = _ardupilot_dir()
pytestmark = [pytest.mark.integration, pytest.mark.firmware,
              pytest.mark.skipif(ARDUPILOT is None, reason="the real ArduPilot SITL firmware is not here "
                                 "(../shared/ardupilot/run-sitl relative to the repository, or /work/shared/ardupilot)")]
COMPANION = [sys.executable, "-m", "companion.cli", "run"]
SPEEDUP = 5.0
NEUTRAL_US = 1500


class Firmware:
    """``run-sitl rover -I N``: boots once something connects to SERIAL0 (TCP 5760+10N)."""

    def __init__(self, tmp_path: Path, instance: int, speedup: float = SPEEDUP):
        self.serial0, self.serial1 = 5760 + 10 * instance, 5762 + 10 * instance
        for port in (self.serial0, self.serial1):
            with socket.socket() as s:
                if s.connect_ex(("127.0.0.1", port)) == 0:
                    pytest.fail(f"port {port} is already in use: another firmware instance -I {instance} runs")
        self.log = open(tmp_path / f"firmware{instance}.log", "w")
        self.proc = subprocess.Popen([str(ARDUPILOT / "run-sitl"), "rover", "-I", str(instance), "--speedup",
                                      str(speedup), "--workdir", str(tmp_path / f"fw{instance}")],
                                     stdout=self.log, stderr=subprocess.STDOUT)
        deadline = time.monotonic() + 15
        while time.monotonic() < deadline:  # listening, without connecting (that would start the boot)
            out = subprocess.run(["ss", "-ltn", f"sport = :{self.serial0}"], capture_output=True, text=True).stdout
            if str(self.serial0) in out:
                return
            if self.proc.poll() is not None:
                break
            time.sleep(0.05)
        self.stop()
        pytest.fail(f"the firmware did not listen on {self.serial0}: {(tmp_path / f'firmware{instance}.log').read_text()}")

    def observer(self, timeout_s: float = 20.0):
        """A second MAVLink connection on SERIAL1 (the firmware opens it once it booted)."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            try:
                c = mavutil.mavlink_connection(f"tcp:127.0.0.1:{self.serial1}", source_system=250, retries=0)
                if c.wait_heartbeat(timeout=5) is not None:
                    return c
                c.close()
            except OSError:
                time.sleep(0.2)
        pytest.fail("no heartbeat on SERIAL1")

    def stop(self) -> None:
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(5)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        self.log.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.stop()


def _controller(tmp_path):
    # a soft surge-heading set: this test proves the plumbing on the real firmware, not the law
    p = tmp_path / "ctrl.yaml"
    p.write_text("name: motorboat_test\nprofile: surge-heading\nrate_hz: 50\nsource: test\n"
                 "surge: {eta: 0.1, phi: 1.0, boundary: sat, reference_time_constant_s: 2}\n"
                 "yaw_rate: {eta: 0.05, phi: 0.5, boundary: sat}\n"
                 "heading: {gain_per_s: 0.2, max_yaw_rate_deg_s: 5}\n")
    return p


def _companion(fw: Firmware, tmp_path: Path, *extra: str) -> list[str]:
    return [*COMPANION, "--connect", f"tcp:127.0.0.1:{fw.serial0}", "--vehicle", "motorboat",
            "--controller", str(_controller(tmp_path)), "--clock", "vehicle", "--speedup", str(SPEEDUP),
            "--log-level", "info", "--set-override-timeout", *extra]


def test_explicit_rate_denied_by_the_real_firmware_is_refused_with_the_fix(tmp_path):
    with Firmware(tmp_path, instance=6) as fw:
        r = subprocess.run(_companion(fw, tmp_path, "--rate", "50"), capture_output=True, text=True, timeout=60,
                           env=gcs_env(tmp_path))
    assert r.returncode == 3, r.stderr
    assert "autopilot GCS sysid: MAV_GCS_SYSID = 255" in r.stderr
    assert "denied ATTITUDE at --rate 50 Hz (fastest accepted 40 Hz): run with --rate 40" in r.stderr
    assert "set SCHED_LOOP_RATE" in r.stderr


def test_companion_drives_the_real_motorboat_and_leaves_it_neutral(tmp_path):
    """Start on rover motorboat: MAV_GCS_SYSID read, ATTITUDE 50 Hz denied -> 40 Hz, rudder ->
    SERVO1 and throttle -> SERVO3 by function, a 2 m/s surge step (SERVO3 above neutral, the
    boat speeds up), SIGTERM, then SERVO_OUTPUT_RAW neutral within 0.5 s of firmware time."""
    mission = tmp_path / "m.yaml"
    mission.write_text("name: m\nsteps:\n  - {duration_s: 120, surge_m_s: 2.0, heading_deg: here}\n")
    with Firmware(tmp_path, instance=5) as fw:
        proc = subprocess.Popen(_companion(fw, tmp_path, "--arm", "--mission", str(mission), "--log",
                                           str(tmp_path / "log")),
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=gcs_env(tmp_path))
        try:
            obs = fw.observer()
            for msg_id, interval_us in ((36, 40_000), (74, 100_000), (2, 100_000)):  # SERVO_OUTPUT_RAW 25 Hz, VFR_HUD, SYSTEM_TIME
                obs.mav.command_long_send(1, 1, 511, 0, msg_id, interval_us, 0, 0, 0, 0, 0)
            servo: list[tuple[float, int, int]] = []   # (firmware s, servo1, servo3)
            speed: list[tuple[float, float]] = []      # (firmware s, groundspeed)
            fw_s = 0.0
            term_fw_s = exit_fw_s = None
            deadline = time.monotonic() + 50
            while time.monotonic() < deadline:
                m = obs.recv_match(type=["SERVO_OUTPUT_RAW", "VFR_HUD", "SYSTEM_TIME"], blocking=True, timeout=0.1)
                if m is not None:
                    if m.get_type() == "SERVO_OUTPUT_RAW":
                        fw_s = max(fw_s, m.time_usec / 1e6)
                        servo.append((m.time_usec / 1e6, m.servo1_raw, m.servo3_raw))
                    elif m.get_type() == "SYSTEM_TIME":
                        fw_s = max(fw_s, m.time_boot_ms / 1e3)
                    elif m.get_type() == "VFR_HUD":
                        speed.append((fw_s, m.groundspeed))
                if term_fw_s is None and proc.poll() is not None:
                    pytest.fail(f"the companion stopped by itself: {proc.communicate()[1][-3000:]}")
                driving = [t for t, _, s3 in servo if s3 > NEUTRAL_US + 20]
                if term_fw_s is None and driving and fw_s - driving[0] > 4.0:  # 4 s of surge step
                    proc.send_signal(signal.SIGTERM)
                    term_fw_s = fw_s
                if term_fw_s is not None and exit_fw_s is None and proc.poll() is not None:
                    exit_fw_s = fw_s
                if exit_fw_s is not None and fw_s > exit_fw_s + 4.0:  # past RC_OVERRIDE_TIME
                    break
            out, err = proc.communicate(timeout=15)
            obs.close()
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.wait()
    (tmp_path / "companion.err").write_text(err)
    assert proc.returncode == 0 and '"stop": "signal SIGTERM"' in out, err[-3000:]
    assert "autopilot GCS sysid: MAV_GCS_SYSID = 255" in err
    assert "rudder -> SERVO1 (GroundSteering), throttle -> SERVO3 (Throttle)" in err
    assert "ATTITUDE at 50 Hz denied, 40 Hz accepted: the control loop runs at 40 Hz" in err
    served = float(re.search(r"ATTITUDE served at ([\d.]+) Hz", err).group(1))
    assert 36.0 <= served <= 44.0, served
    assert exit_fw_s is not None, "the companion did not exit within the test's time"
    commanding = [(t, s1, s3) for t, s1, s3 in servo if t < term_fw_s]
    start_s = min(t for t, _, s3 in commanding if s3 != NEUTRAL_US)
    assert max(s3 for _, _, s3 in commanding) > NEUTRAL_US + 15   # the throttle on SERVO3 moved ahead
    v0 = max([v for t, v in speed if t <= start_s] or [0.0])
    v_max = max(v for t, v in speed if start_s < t <= term_fw_s)
    assert v0 < 0.3 and v_max > 1.0, (v0, v_max)                  # and the boat sped up
    # neutral: the first sample after which SERVO1 and SERVO3 stay at trim to the end (4 s after exit)
    last_off = max([t for t, s1, s3 in servo if (s1, s3) != (NEUTRAL_US, NEUTRAL_US)] or [term_fw_s])
    neutral_s = min(t for t, _, _ in servo if t > last_off)
    after_exit_s = neutral_s - exit_fw_s
    after_term_s = neutral_s - term_fw_s
    print(f"firmware: neutral {after_term_s:.3f} s after SIGTERM, {after_exit_s:.3f} s after exit "
          f"(servo samples every {1 / 25:.2f} s), peak speed {v_max:.2f} m/s")
    assert after_exit_s <= 0.5
    assert servo[-1][0] > exit_fw_s + 3.5 and servo[-1][1:] == (NEUTRAL_US, NEUTRAL_US)
