"""The companion against the REAL ArduPilot Rover firmware (``../shared/ardupilot``, motorboat model).

Skipped with the reason when that folder is absent (a user's fresh clone); CI has it.  Each
test starts its own firmware instance (-I 5..9, TCP 5760+10N) in a temporary working folder
and stops it by its PID.  The companion runs with ``--set-override-timeout``: it sets the
firmware's RC_OVERRIDE_TIME from its default 3 s to 1 s (and reads the echo), as the companion
requires; the release, not that timeout, is what must bring the outputs back.
"""
from __future__ import annotations

import re
import signal
import socket
import struct
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from pymavlink import mavutil

from smc_tools.bridged_firmware import listening_tcp
from tests.sitl.sitl_process import NO_WATCHDOG, gcs_env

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


_listening = listening_tcp   # the one /proc/net/tcp LISTEN check (smc_tools.bridged_firmware)


class Firmware:
    """``run-sitl VEHICLE -I N [EXTRA...]`` (rover by default): boots once something connects to
    SERIAL0 (TCP 5760+10N)."""

    def __init__(self, tmp_path: Path, instance: int, speedup: float = SPEEDUP, vehicle: str = "rover",
                 extra: tuple[str, ...] = ()):
        self.serial0, self.serial1 = 5760 + 10 * instance, 5762 + 10 * instance
        for port in (self.serial0, self.serial1):
            with socket.socket() as s:
                if s.connect_ex(("127.0.0.1", port)) == 0:
                    pytest.fail(f"port {port} is already in use: another firmware instance -I {instance} runs")
        self.log = open(tmp_path / f"firmware{instance}.log", "w")
        self.proc = subprocess.Popen([str(ARDUPILOT / "run-sitl"), vehicle, "-I", str(instance), "--speedup",
                                      f"{speedup:g}", *extra, "--workdir", str(tmp_path / f"fw{instance}")],
                                     stdout=self.log, stderr=subprocess.STDOUT, env=gcs_env(tmp_path))
        deadline = time.monotonic() + 15
        while time.monotonic() < deadline:  # listening, without connecting (that would start the boot)
            if _listening(self.serial0):
                return
            if self.proc.poll() is not None:
                break
            time.sleep(0.05)
        self.stop()
        pytest.fail(f"the firmware did not listen on {self.serial0}: {(tmp_path / f'firmware{instance}.log').read_text()}")

    @property
    def url(self) -> str:
        return f"tcp:127.0.0.1:{self.serial0}"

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
            *NO_WATCHDOG, "--set-override-timeout", "--log-level", "info", *extra]


def test_explicit_rate_denied_by_the_real_firmware_is_refused_with_the_fix(tmp_path):
    with Firmware(tmp_path, instance=6) as fw:
        r = subprocess.run(_companion(fw, tmp_path, "--rate", "50"), capture_output=True, text=True, timeout=60,
                           env=gcs_env(tmp_path))
    assert r.returncode == 3, r.stderr
    assert "autopilot GCS sysid: MAV_GCS_SYSID = 255" in r.stderr
    assert "denied ATTITUDE at --rate 50 Hz (fastest accepted 40 Hz): run with --rate 40" in r.stderr
    assert "set SCHED_LOOP_RATE" in r.stderr


def test_skid_steer_file_on_the_rudder_boat_is_refused_naming_the_parameters(tmp_path):
    with Firmware(tmp_path, instance=8) as fw:
        cmd = _companion(fw, tmp_path)
        cmd[cmd.index("motorboat")] = "otter"   # ThrottleLeft/Right 73/74: not this firmware's layout
        r = subprocess.run(cmd, capture_output=True, text=True, timeout=60, env=gcs_env(tmp_path))
    assert r.returncode == 3, r.stderr
    assert ("SERVO1_FUNCTION is 26 (GroundSteering), the vehicle file's left_propeller needs 73 (ThrottleLeft): "
            "param set SERVO1_FUNCTION 73") in r.stderr
    assert ("SERVO3_FUNCTION is 70 (Throttle), the vehicle file's right_propeller needs 74 (ThrottleRight): "
            "param set SERVO3_FUNCTION 74") in r.stderr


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
                if exit_fw_s is not None and fw_s > exit_fw_s + 4.0:  # well past RC_OVERRIDE_TIME (1 s)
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


class RadioSender:
    """The firmware's simulated RC receiver (UDP 5501+10N, sixteen little-endian PWMs) held at
    given sticks, 50 Hz of wall time, so a released channel visibly returns to *this* value."""
    SITL_DEFAULT = [1500, 1500, 1500, 1500, 1800, 1000, 1000, 1800] + [1500] * 8  # ch8 1800: MODE6 MANUAL

    def __init__(self, instance: int, **channels: int):
        self.values = list(self.SITL_DEFAULT)
        for name, v in channels.items():
            self.values[int(name[2:]) - 1] = v
        self.addr = ("127.0.0.1", 5501 + 10 * instance)
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.stop_event = threading.Event()
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self):
        while not self.stop_event.wait(0.02):
            self.sock.sendto(struct.pack("<16H", *self.values), self.addr)

    def close(self):
        self.stop_event.set()
        self.thread.join(1.0)
        self.sock.close()


def test_release_hands_steering_back_to_the_radio_at_once(tmp_path):
    """The release (not RC_OVERRIDE_TIME, set to 1 s) ends the override: with the radio's steering
    moved to 1650 us while the companion drives (it is centred for arming: Rover refuses to arm
    with "Roll (RC1) is not neutral"), SERVO1 leaves the companion's neutral for the radio's
    value right at the exit."""
    mission = tmp_path / "m.yaml"
    mission.write_text("name: m\nsteps:\n  - {duration_s: 120, surge_m_s: 1.0, heading_deg: here}\n")
    with Firmware(tmp_path, instance=7) as fw:
        radio = RadioSender(7)
        proc = subprocess.Popen(_companion(fw, tmp_path, "--arm", "--mission", str(mission)),
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=gcs_env(tmp_path))
        try:
            obs = fw.observer()
            obs.mav.command_long_send(1, 1, 511, 0, 36, 40_000, 0, 0, 0, 0, 0)  # SERVO_OUTPUT_RAW 25 Hz
            servo: list[tuple[float, int, int]] = []
            fw_s = 0.0
            term_fw_s = exit_fw_s = None
            deadline = time.monotonic() + 50
            while time.monotonic() < deadline:
                m = obs.recv_match(type="SERVO_OUTPUT_RAW", blocking=True, timeout=0.1)
                if m is not None:
                    fw_s = max(fw_s, m.time_usec / 1e6)
                    servo.append((m.time_usec / 1e6, m.servo1_raw, m.servo3_raw))
                if term_fw_s is None and proc.poll() is not None:
                    pytest.fail(f"the companion stopped by itself: {proc.communicate()[1][-3000:]}")
                driving = [t for t, _, s3 in servo if s3 > NEUTRAL_US + 5]
                if driving and radio.values[0] != 1650:
                    radio.values[0] = 1650   # hidden behind the companion's override until released
                if term_fw_s is None and driving and fw_s - driving[0] > 2.0:
                    proc.send_signal(signal.SIGTERM)
                    term_fw_s = fw_s
                if term_fw_s is not None and exit_fw_s is None and proc.poll() is not None:
                    exit_fw_s = fw_s
                if exit_fw_s is not None and fw_s > exit_fw_s + 4.0:
                    break
            out, err = proc.communicate(timeout=15)
            obs.close()
        finally:
            radio.close()
            if proc.poll() is None:
                proc.kill()
                proc.wait()
    assert proc.returncode == 0 and '"stop": "signal SIGTERM"' in out, err[-3000:]
    assert exit_fw_s is not None
    # the companion's neutral phase: SERVO1 at trim after the SIGTERM
    neutral = [t for t, s1, _ in servo if t > term_fw_s and s1 == NEUTRAL_US]
    assert neutral, "no neutral phase seen"
    radio_back_s = min(t for t, s1, _ in servo if t > neutral[0] and s1 >= 1600)
    print(f"firmware: steering back to the radio {radio_back_s - exit_fw_s:+.3f} s from the companion's exit, "
          f"{radio_back_s - term_fw_s:.3f} s after SIGTERM")
    assert radio_back_s - exit_fw_s <= 0.5          # released at the exit, not ...
    # ... by RC_OVERRIDE_TIME (1 s) lapsing after the last neutral frame (the neutral phase is 0.3 s)
    assert radio_back_s - neutral[0] < 0.9
    # from then on the radio's steering, and the throttle (slewed down by Rover's MOT_SLEWRATE) neutral
    late = [(round(t - exit_fw_s, 2), s1, s3) for t, s1, s3 in servo if t > exit_fw_s + 0.5]
    assert late and late[-1][0] > 3.5
    assert all(s1 >= 1600 and s3 == NEUTRAL_US for _, s1, s3 in late), late[:40]
