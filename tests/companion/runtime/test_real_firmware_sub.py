"""Surge-roll against the REAL ArduSub firmware (``../shared/ardupilot``, ``--model vectored``):
``companion init`` finds the Vectored layout, then seed 000's AUV file with
``ardusub_vectored_surge_roll`` runs ``default_surge-roll`` through ArduSub's forward and roll
axes.  Instance -I 12 (TCP 5880), 5x (10x saves ~9 s but measured surge 0.511-0.514 m/s, at the
bound's edge; 5x: 0.512-0.513); skipped with the reason when the firmware is absent."""
from __future__ import annotations

import subprocess
import sys
import time

import numpy as np
import pytest
import yaml

from companion.plot import read_log
from tests.companion.runtime.test_real_firmware import ARDUPILOT, Firmware
from tests.sitl.sitl_process import NO_WATCHDOG, gcs_env

pytestmark = [pytest.mark.integration, pytest.mark.firmware,
              pytest.mark.skipif(ARDUPILOT is None, reason="the real ArduPilot SITL firmware is not here "
                                 "(../shared/ardupilot/run-sitl relative to the repository, or /work/shared/ardupilot)")]
CLI = [sys.executable, "-m", "companion.cli"]
INSTANCE, SPEEDUP = 12, 5.0
EKF_POS_HORIZ_ABS, EKF_CONST_POS_MODE = 0x10, 0x80


def _wait_ekf_uses_gps(serial1: int, timeout_s: float = 60.0) -> None:
    """The companion waits for the EKF's GPS use on boats only (a real sub has no GPS under water);
    the SITL sub has GPS and its speed estimate wanders until the EKF uses it (one run in five
    measured 0.42-0.52 m/s for a 0.5 m/s set-point), so the test waits, on a second link."""
    from pymavlink import mavutil
    conn = mavutil.mavlink_connection(f"tcp:127.0.0.1:{serial1}", source_system=250, retries=3)
    try:
        conn.wait_heartbeat(timeout=10)
        conn.mav.command_long_send(1, 1, 511, 0, 193, 200_000, 0, 0, 0, 0, 0)   # EKF_STATUS_REPORT 5 Hz
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            m = conn.recv_match(type="EKF_STATUS_REPORT", blocking=True, timeout=0.5)
            if m is not None and m.flags & EKF_POS_HORIZ_ABS and not m.flags & EKF_CONST_POS_MODE:
                return
        pytest.fail(f"ArduSub's EKF did not use GPS within {timeout_s:g} s")
    finally:
        conn.close()


def _second_half_mean(c, name, column):
    """The mean of ``column`` over the second half of mission step ``name`` (the issue's steady figure)."""
    sel = c["step"] == name
    t = c["t_s"][sel]
    tail = t >= t[0] + 0.5 * (t[-1] - t[0])
    return float(np.mean(c[column][sel][tail]))


def vectored_sub(tmp_path, instance: int, speedup: float = SPEEDUP) -> Firmware:
    """``run-sitl sub --model vectored -I N``; it boots once something connects."""
    return Firmware(tmp_path, instance, speedup, vehicle="sub", extra=("--model", "vectored"))


def test_ardusub_vectored_init_and_surge_roll_on_the_real_firmware(tmp_path):
    env = gcs_env(tmp_path)
    with vectored_sub(tmp_path, INSTANCE) as fw:
        r = subprocess.run(CLI + ["init", "--connect", fw.url, "--out", str(tmp_path / "sub.yaml")],
                           capture_output=True, text=True, timeout=60, env=env)
        assert r.returncode == 0, r.stderr
        _wait_ekf_uses_gps(serial1=fw.serial1)
        doc = yaml.safe_load((tmp_path / "sub.yaml").read_text())
        assert doc["layout"] == "vectored" and [a["servo_function"] for a in doc["actuators"]] == [33, 34]
        r = subprocess.run(CLI + ["run", "--connect", fw.url, "--vehicle", "auv_2dof", "--controller",
                                  "ardusub_vectored_surge_roll", "--log", str(tmp_path / "run"), "--clock", "vehicle",
                                  "--speedup", f"{SPEEDUP:g}", *NO_WATCHDOG, "--arm", "--set-override-timeout"],
                           capture_output=True, text=True, timeout=240, env=env)
        assert r.returncode == 0, r.stderr[-3000:]
    c = read_log(tmp_path / "run" / "latest" / "companion.csv")
    surge = _second_half_mean(c, "surge step", "surge_m_s")
    roll = np.degrees(_second_half_mean(c, "roll 10 deg/s", "roll_rate_rad_s"))
    stopped = np.degrees(_second_half_mean(c, "roll stop", "roll_rate_rad_s"))
    print(f"surge {surge:.3f} m/s, roll {roll:.2f} deg/s, after stop {stopped:.2f} deg/s")
    assert abs(surge - 0.5) <= 0.03 * 0.5        # issue 11: surge 0.5 m/s within 3 %
    assert abs(roll - 10.0) <= 1.0               # roll rate 10 deg/s within 10 %
    assert abs(stopped) <= 1.0                   # and it stops (the seed law kept rolling at 38 deg/s)
