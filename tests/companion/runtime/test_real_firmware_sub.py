"""Surge-roll against the REAL ArduSub firmware (``../shared/ardupilot``, ``--model vectored``):
``companion init`` finds the Vectored layout, then seed 000's AUV file with
``ardusub_vectored_surge_roll`` runs ``default_surge-roll`` through ArduSub's forward and roll
axes.  Instance -I 12 (TCP 5880), 5x; skipped with the reason when the firmware is absent."""
from __future__ import annotations

import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import yaml

from companion.plot import read_log
from tests.companion.runtime.test_real_firmware import ARDUPILOT, _listening
from tests.sitl.sitl_process import gcs_env

pytestmark = [pytest.mark.integration, pytest.mark.firmware,
              pytest.mark.skipif(ARDUPILOT is None, reason="the real ArduPilot SITL firmware is not here "
                                 "(../shared/ardupilot/run-sitl relative to the repository, or /work/shared/ardupilot)")]
CLI = [sys.executable, "-m", "companion.cli"]
INSTANCE, PORT, SPEEDUP = 12, 5880, 5.0


def _second_half_mean(c, name, column):
    sel = c["step"] == name
    t = c["t_s"][sel]
    tail = t >= t[0] + 0.5 * (t[-1] - t[0])
    return float(np.mean(c[column][sel][tail]))


def test_ardusub_vectored_init_and_surge_roll_on_the_real_firmware(tmp_path):
    env = gcs_env(tmp_path)
    log = open(tmp_path / "firmware.log", "w")
    fw = subprocess.Popen([str(ARDUPILOT / "run-sitl"), "sub", "--model", "vectored", "-I", str(INSTANCE), "--speedup",
                           f"{SPEEDUP:g}", "--workdir", str(tmp_path / "fw")], stdout=log, stderr=subprocess.STDOUT,
                          env=env)
    try:
        deadline = time.monotonic() + 15
        while not _listening(PORT) and time.monotonic() < deadline and fw.poll() is None:
            time.sleep(0.05)
        url = f"tcp:127.0.0.1:{PORT}"
        r = subprocess.run(CLI + ["init", "--connect", url, "--out", str(tmp_path / "sub.yaml")], capture_output=True,
                           text=True, timeout=60, env=env)
        assert r.returncode == 0, r.stderr
        doc = yaml.safe_load((tmp_path / "sub.yaml").read_text())
        assert doc["layout"] == "vectored" and [a["servo_function"] for a in doc["actuators"]] == [33, 34]
        r = subprocess.run(CLI + ["run", "--connect", url, "--vehicle", "auv_2dof", "--controller",
                                  "ardusub_vectored_surge_roll", "--log", str(tmp_path / "run"), "--clock", "vehicle",
                                  "--speedup", f"{SPEEDUP:g}", "--arm", "--set-override-timeout"],
                           capture_output=True, text=True, timeout=240, env=env)
        assert r.returncode == 0, r.stderr[-3000:]
    finally:
        fw.send_signal(signal.SIGTERM)
        try:
            fw.wait(5)
        except subprocess.TimeoutExpired:
            fw.kill()
            fw.wait()
        log.close()
    c = read_log(tmp_path / "run" / "latest" / "companion.csv")
    surge = _second_half_mean(c, "surge step", "surge_m_s")
    roll = np.degrees(_second_half_mean(c, "roll 10 deg/s", "roll_rate_rad_s"))
    stopped = np.degrees(_second_half_mean(c, "roll stop", "roll_rate_rad_s"))
    print(f"surge {surge:.3f} m/s, roll {roll:.2f} deg/s, after stop {stopped:.2f} deg/s")
    assert abs(surge - 0.5) <= 0.03 * 0.5        # issue 11: surge 0.5 m/s within 3 %
    assert abs(roll - 10.0) <= 1.0               # roll rate 10 deg/s within 10 %
    assert abs(stopped) <= 1.0                   # and it stops (the seed law kept rolling at 38 deg/s)
