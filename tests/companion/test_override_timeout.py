"""The safe setting is the default: against the autopilot as shipped (RC_OVERRIDE_TIME 3 s) the
companion either refuses to start (test_cli_errors) or, with --set-override-timeout, sets 1 s
first; then a SIGKILL of the companion while driving, or a cut of its UDP link, leaves the
outputs neutral within 1.5 s (measured from SERVO_OUTPUT_RAW on a separate SITL link), and a
SIGKILL loses at most a second of the logs."""
from __future__ import annotations

import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from pymavlink import mavutil

from tests.companion.udp_proxy import UdpProxy
from tests.sitl.sitl_process import NO_WATCHDOG, SitlProcess

pytestmark = pytest.mark.integration


def _tlog_last_s(path: Path) -> float:
    """Wall time of the last record of a .tlog (8-byte big-endian microseconds, then the frame)."""
    m = mavutil.mavlink_connection(str(path))
    last = None
    while (msg := m.recv_match()) is not None:
        last = msg._timestamp
    m.close()
    return last


@pytest.mark.parametrize("how", ["sigkill", "link-cut"])
def test_outputs_neutral_within_1_5_s(tmp_path, how):
    mission = tmp_path / "m.yaml"
    mission.write_text("name: m\nsteps:\n  - {duration_s: 600, surge_m_s: 1.5, heading_deg: 0}\n")
    with SitlProcess(vehicle="otter", endpoints=("tcpin:127.0.0.1:0", "udpin:127.0.0.1:0")) as sitl:
        proxy = UdpProxy(sitl.udp_port)
        proxy.start()
        watcher = mavutil.mavlink_connection(f"tcp:127.0.0.1:{sitl.tcp_port}", source_system=250)
        watcher.wait_heartbeat(timeout=5)
        watcher.mav.param_request_read_send(1, 1, b"RC_OVERRIDE_TIME", -1)
        shipped = watcher.recv_match(type="PARAM_VALUE", blocking=True, timeout=5)
        watcher.mav.command_long_send(1, 1, 511, 0, 36, 20_000, 0, 0, 0, 0, 0)   # SERVO_OUTPUT_RAW at 50 Hz
        outputs: list[tuple[float, int]] = []
        stop = threading.Event()

        def read():
            while not stop.is_set():
                m = watcher.recv_match(type="SERVO_OUTPUT_RAW", blocking=True, timeout=0.2)
                if m is not None:
                    outputs.append((time.time(), m.servo1_raw))
        reader = threading.Thread(target=read, daemon=True)
        reader.start()
        proc = subprocess.Popen([sys.executable, "-m", "companion.cli", "run", "--connect",
                                 f"udpout:127.0.0.1:{proxy.port}", "--vehicle", "otter", "--controller",
                                 "touristant_surge_heading", "--mission", str(mission), "--arm",
                                 "--set-override-timeout", "--log", str(tmp_path / "log"),
                                 # the watchdog is not under test: a 60 ms stall of this loaded machine
                                 # released the outputs before the kill once (CI, 3 workers on 2 cores)
                                 *NO_WATCHDOG],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        try:
            deadline = time.monotonic() + 40
            while time.monotonic() < deadline and not any(p > 1600 for _, p in outputs[-5:]):
                assert proc.poll() is None, proc.stderr.read()
                time.sleep(0.05)
            assert any(p > 1600 for _, p in outputs[-5:]), "not driving"
            time.sleep(2.0)
            t0 = time.time()
            if how == "sigkill":
                proc.send_signal(signal.SIGKILL)
            else:
                proxy.drop = True
            time.sleep(3.0)
        finally:
            if proc.poll() is None:
                proc.send_signal(signal.SIGTERM)
            proc.communicate(timeout=20)
            stop.set()
            reader.join(2)
            watcher.close()
            proxy.stop()
    assert shipped.param_value == pytest.approx(3.0)          # the autopilot as shipped
    before = [p for t, p in outputs if t0 - 0.5 <= t < t0]
    assert before and all(p > 1600 for p in before)             # driving up to the kill / cut
    neutral = [t for t, p in outputs if t > t0 and p == 1500]
    assert neutral, outputs[-20:]
    after_s = neutral[0] - t0
    assert all(p == 1500 for t, p in outputs if t >= neutral[0])  # and it stays neutral
    print(f"{how}: outputs neutral {after_s:.2f} s after (RC_OVERRIDE_TIME set to 1 s by the companion)")
    assert after_s <= 1.5
    if how == "sigkill":   # nothing lost but the last second: the CSV and the tlog are flushed
        run = tmp_path / "log" / "latest"
        lines = (run / "companion.csv").read_text().splitlines()
        header = lines[0].split(",")
        last_wall = float(lines[-1].split(",")[header.index("wall_s")]) if len(lines[-1].split(",")) == len(header) \
            else float(lines[-2].split(",")[header.index("wall_s")])
        tlog_last = _tlog_last_s(run / "companion.tlog")
        print(f"sigkill: last CSV row {t0 - last_wall:.3f} s and last tlog record {t0 - tlog_last:.3f} s "
              f"before the kill")
        assert t0 - last_wall <= 1.0 and t0 - tlog_last <= 1.0
