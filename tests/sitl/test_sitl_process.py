"""The SITL as a process on real TCP/UDP sockets and a pseudo-terminal, seen through pymavlink."""
import os
import random
import socket
import subprocess
import sys
import time

import pytest
from pymavlink import mavutil

from tests.sitl.sitl_process import SitlProcess

pytestmark = pytest.mark.integration


def _connect(url, **kw):
    m = mavutil.mavlink_connection(url, source_system=255, source_component=190, **kw)
    return m


def _hello(m):
    """udpout clients must speak first so the SITL's udpin learns where to answer."""
    m.mav.heartbeat_send(6, 8, 0, 0, 0)


def _param(m, name="SYSID_MYGCS", timeout=5.0):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        m.mav.param_request_read_send(1, 1, name.encode(), -1)
        msg = m.recv_match(type="PARAM_VALUE", blocking=True, timeout=0.5)
        if msg is not None and msg.param_id == name:
            return msg
    return None


def _attitude_rate(m, window_s=2.0):
    """ATTITUDE messages per second of sim time (time_boot_ms), robust to wall-clock speed."""
    stamps = []
    deadline = time.monotonic() + window_s
    while time.monotonic() < deadline:
        msg = m.recv_match(type="ATTITUDE", blocking=True, timeout=0.5)
        if msg is not None:
            stamps.append(msg.time_boot_ms)
    if len(stamps) < 2:
        return 0.0
    return (len(stamps) - 1) / ((stamps[-1] - stamps[0]) / 1000.0)


@pytest.fixture(scope="module")
def sitl():
    with SitlProcess(speedup=2.0) as s:
        yield s


def test_two_clients_at_once_with_their_own_stream_rates(sitl):
    tcp = _connect(f"tcp:127.0.0.1:{sitl.tcp_port}")
    udp = _connect(f"udpout:127.0.0.1:{sitl.udp_port}")
    try:
        _hello(udp)
        assert tcp.wait_heartbeat(timeout=5) and udp.wait_heartbeat(timeout=5)
        assert _param(tcp).param_value == 255.0 and _param(udp).param_value == 255.0
        tcp.mav.command_long_send(1, 1, 511, 0, 30, 50_000, 0, 0, 0, 0, 0)   # ATTITUDE 20 Hz on tcp
        ack = tcp.recv_match(type="COMMAND_ACK", blocking=True, timeout=5)
        assert ack.command == 511 and ack.result == 0
        assert _attitude_rate(tcp) == pytest.approx(20.0, rel=0.15)
        assert _attitude_rate(udp) == pytest.approx(1.0, rel=0.5)       # Rover's default EXTRA1 1 Hz
    finally:
        tcp.close()
        udp.close()


def test_serial_pty_endpoint(sitl):
    ser = _connect(sitl.pty_path, baud=115200)
    try:
        hb = ser.wait_heartbeat(timeout=5)
        assert hb.type == 11 and hb.autopilot == 3
        assert _param(ser, "RC_OVERRIDE_TIME").param_value == pytest.approx(3.0)
        ser.mav.command_long_send(1, 1, 31000, 0, 0, 0, 0, 0, 0, 0, 0)
        ack = ser.recv_match(type="COMMAND_ACK", blocking=True, timeout=5)
        assert ack.command == 31000 and ack.result == 3
    finally:
        ser.close()


def test_fuzz_every_endpoint_then_it_still_answers(sitl):
    rnd = random.Random(42)
    template = mavutil.mavlink.MAVLink(None, srcSystem=255, srcComponent=190)
    good = [template.param_request_read_encode(1, 1, b"SYSID_MYGCS", -1).pack(template),
            template.heartbeat_encode(6, 8, 0, 0, 0).pack(template),
            template.command_long_encode(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0).pack(template)]

    def frames(n):
        for i in range(n):
            g = bytearray(rnd.choice(good))
            kind = i % 4
            if kind == 0:
                yield bytes(rnd.getrandbits(8) for _ in range(rnd.randint(1, 200)))
            elif kind == 1:
                yield bytes(g[:rnd.randint(1, len(g) - 1)])
            elif kind == 2:
                g[rnd.randrange(len(g))] ^= 1 << rnd.randrange(8)
                yield bytes(g)
            else:
                g[7:10] = bytes(rnd.getrandbits(8) for _ in range(3))  # unknown message id
                yield bytes(g)

    with socket.create_connection(("127.0.0.1", sitl.tcp_port)) as s:
        for f in frames(2000):
            s.sendall(f)
    u = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    for f in frames(2000):
        u.sendto(f, ("127.0.0.1", sitl.udp_port))
    u.close()
    fd = os.open(sitl.pty_path, os.O_RDWR | os.O_NOCTTY)
    for f in frames(1000):
        os.write(fd, f)
    os.close(fd)
    time.sleep(0.5)
    assert sitl.proc.poll() is None
    for url, kw in ((f"tcp:127.0.0.1:{sitl.tcp_port}", {}), (f"udpout:127.0.0.1:{sitl.udp_port}", {}),
                    (sitl.pty_path, {"baud": 115200})):
        m = _connect(url, **kw)
        try:
            # the fuzz may end inside a frame that declares 255 bytes of payload and a signature: where
            # the parser outlives the fuzz (the serial line, the udpin port) that frame swallows the
            # next 280 bytes, nine of _param's 32-byte requests, before its CRC fails and the parser
            # resyncs (CI missed the answer once on a loaded machine).  Flushed as a GCS would.
            m.write(bytes(300))
            _hello(m)
            assert m.wait_heartbeat(timeout=5), url
            assert _param(m).param_value == 255.0, url
        finally:
            m.close()


def test_udpout_to_a_ground_station_port(tmp_path):
    gcs = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    gcs.bind(("127.0.0.1", 0))
    port = gcs.getsockname()[1]
    gcs.close()
    with SitlProcess(endpoints=(f"udpout:127.0.0.1:{port}",)):
        m = _connect(f"udpin:127.0.0.1:{port}")
        try:
            assert m.wait_heartbeat(timeout=5).type == 11
            assert _param(m).param_value == 255.0
        finally:
            m.close()


def test_speedup_20x_runs_sim_time_20_times_faster():
    with SitlProcess(speedup=20.0, endpoints=("tcpin:127.0.0.1:0",)) as s:
        m = _connect(f"tcp:127.0.0.1:{s.tcp_port}")
        try:
            m.mav.command_long_send(1, 1, 511, 0, 2, 100_000, 0, 0, 0, 0, 0)  # SYSTEM_TIME 10 Hz sim
            first = m.recv_match(type="SYSTEM_TIME", blocking=True, timeout=5)
            t0 = time.monotonic()
            time.sleep(2.0)
            last = None
            while (msg := m.recv_match(type="SYSTEM_TIME", blocking=False)) is not None:
                last = msg
            wall = time.monotonic() - t0
            ratio = (last.time_boot_ms - first.time_boot_ms) / 1000.0 / wall
            assert ratio == pytest.approx(20.0, rel=0.25)
        finally:
            m.close()


def test_sigterm_exits_cleanly():
    s = SitlProcess(endpoints=("tcpin:127.0.0.1:0", "pty"))
    time.sleep(0.3)
    assert s.stop() == 0


def test_a_bad_vehicle_file_stops_before_serving(tmp_path):
    bad = tmp_path / "boat.yaml"
    bad.write_text((__import__("companion.config.vehicle", fromlist=["x"]).VEHICLE_DIR / "otter.yaml")
                   .read_text().replace("mass_kg: 80.0", "mass_kg: -3"))
    r = subprocess.run([sys.executable, "-m", "sitl.cli", "run", "--vehicle", str(bad), "--exit-after", "5"],
                       capture_output=True, text=True, timeout=30)
    assert r.returncode == 2
    assert str(bad) in r.stderr and "rigid_body.mass_kg" in r.stderr and "0.1 .. 1e+06" in r.stderr
