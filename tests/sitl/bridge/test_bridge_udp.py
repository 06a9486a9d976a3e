"""``sitl bridge`` as a process on a real UDP socket, against a fake sender of ArduPilot's
documented format: both magics, lost and repeated frames, garbage, a wrong size, a restart."""
from __future__ import annotations

import signal
import subprocess
import sys

import pytest

from sitl.bridge.protocol import MAGIC_32, encode_servo_frame
from tests.sitl.bridge.fake_firmware import BridgeProcess, FakeFirmware

pytestmark = pytest.mark.integration
AHEAD = (1800, 1800, 1500) + (1500,) * 13


@pytest.fixture
def bridge():
    b = BridgeProcess("--vehicle", "mu_asv")
    yield b
    b.stop(signal.SIGKILL, 5)


def test_lockstep_one_reply_per_frame_with_repeats_gaps_garbage_and_a_restart(bridge):
    fw = FakeFirmware(bridge.port, rate_hz=200)
    try:
        times = [fw.frame(n, pwm=AHEAD)["timestamp"] for n in range(200)]   # 1 s of physics
        assert times == pytest.approx([0.005 * (n + 1) for n in range(200)], abs=1e-9)
        moving = fw.frame(200, pwm=AHEAD)
        assert moving["velocity"][0] > 0.0 and moving["imu"]["accel_body"][2] == pytest.approx(-9.80665)

        # a repeat (the firmware re-sends after waiting): the same state again, no new time
        again = fw.frame(200, pwm=AHEAD)
        assert again == moving

        # 32 channels (SERVO_32_ENABLE 1): magic 29569, steps like any other frame
        r = fw.frame(201, pwm=AHEAD + (1500,) * 16, magic=MAGIC_32)
        assert r["timestamp"] == pytest.approx(moving["timestamp"] + 0.005)

        # frames lost on the way: one step, the firmware's clock follows our timestamp
        r = fw.frame(205, pwm=AHEAD)
        assert r["timestamp"] == pytest.approx(moving["timestamp"] + 0.010)

        # garbage and a wrong-size frame: no reply, nothing stepped
        fw.raw(b"GET / HTTP/1.0\r\n\r\n")
        fw.raw(encode_servo_frame(200, 206, AHEAD)[:-2])   # 38 bytes
        assert fw.no_reply()
        r = fw.frame(206, pwm=AHEAD)
        assert r["timestamp"] == pytest.approx(moving["timestamp"] + 0.015)
        north_before_restart = r["position"][0]
        assert north_before_restart > 0.0

        # a new firmware (new port, frame_count back to 0): the plant starts again at rest
        fw2 = FakeFirmware(bridge.port, rate_hz=200)
        r = fw2.frame(0)
        assert r["timestamp"] == pytest.approx(0.005) and r["position"] == [0.0, 0.0, 0.0]
        assert r["velocity"] == [0.0, 0.0, 0.0]
        r = fw2.frame(1)
        assert r["timestamp"] == pytest.approx(0.010)
        fw2.close()
    finally:
        fw.close()
    code, stats, err = bridge.stop(signal.SIGINT)
    assert code == 0, err
    assert stats["frames"] == 200 + 1 + 1 + 1 + 1 + 2 and stats["repeats"] == 1
    assert stats["lost_frames"] == 3 and stats["resets"] == 1 and stats["bad_datagrams"] == 2
    assert stats["frame_rate_hz"] == 200
    bad = [ln for ln in err.splitlines() if "ignored a datagram" in ln]
    assert len(bad) == 2, err   # one line each
    assert "18 bytes, magic 17735: not 18458 (16 channels) or 29569 (32 channels)" in bad[0]
    assert "38 bytes with magic 18458: that magic's frame has 40" in bad[1]
    assert "3 frames lost before 205" in err
    assert "firmware restarted (frame_count went back from 206 to 0): plant reset to the start" in err
    assert "Traceback" not in err


def test_sigterm_stops_cleanly_while_waiting(bridge):
    code, stats, err = bridge.stop(signal.SIGTERM)
    assert code == 0 and stats["frames"] == 0 and "Traceback" not in err


@pytest.mark.parametrize("args, message", [
    (["--vehicle", "auv_2dof"], "frame 'sub': the bridge flies boats"),
    (["--vehicle", "nope"], "nope"),
    (["--wind", "5"], "--wind SPEED_M_S,FROM_DEG: expected 2-2 numbers"),
    (["--port", "70000"], "--port 70000: allowed 0..65535"),
])
def test_bad_arguments_one_line_exit_2(args, message):
    r = subprocess.run([sys.executable, "-m", "sitl.cli", "bridge", "--port", "0", *args], capture_output=True,
                       text=True, timeout=30)
    assert r.returncode == 2 and message in r.stderr and "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1
