"""The link's frame splitter (``companion.runtime.framing``) and what the link does with its frames:
only the messages the companion reads are decoded (by pymavlink, with the same fields), the
others go to the ground station and the .tlog byte for byte; garbage, frames split across reads,
MAVLink 1 and 2, signed frames and bad checksums, as pymavlink's robust parser takes them."""
import inspect
import random
import re
import socket
import time

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from companion.config.controller import load_controller
from companion.config.mission import parse_mission
from companion.config.vehicle import load_vehicle
from companion.runtime.app import Companion
from companion.runtime.clock import WallClock
from companion.runtime.framing import FrameSplitter, RawFrame, crc_mcrf4xx, decode
from companion.runtime.link import AutopilotLink, GcsLink
from companion.runtime.operator import Operator
from companion.runtime.telemetry import Telemetry
from tests.ports import free_udp_port

KEY = bytes(range(32))


def _encoder(sysid=1, compid=1, key=None, timestamp=None):
    mav = mavlink2.MAVLink(None, srcSystem=sysid, srcComponent=compid)
    if key is not None:
        mav.signing.secret_key, mav.signing.sign_outgoing, mav.signing.link_id = key, True, 0
        # MAVLink's 10 us since 2015: a receiver refuses a new stream more than a minute old
        mav.signing.timestamp = timestamp if timestamp is not None else int((time.time() - 1420070400) * 100_000)
    return mav


def _frame(mav, msg, v1=False) -> bytes:
    buf = bytes(msg.pack(mav, force_mavlink1=v1))
    mav.seq = (mav.seq + 1) % 256
    return buf


def _telemetry(mav, v1=False) -> list[bytes]:
    return [_frame(mav, mav.heartbeat_encode(11, 3, 0x81, 0, 4), v1),
            _frame(mav, mav.attitude_encode(1234, 0.1, -0.2, 1.5, 0.01, 0.02, -0.03), v1),
            _frame(mav, mav.vfr_hud_encode(1.2, 1.3, 87, 40, 0.0, 0.0), v1),                 # not read: raw
            _frame(mav, mav.gps_raw_int_encode(5, 3, 350000000, 1398000000, 0, 120, 65535, 130, 9000, 12), v1),
            _frame(mav, mav.battery_status_encode(0, 0, 0, 2500, [12600] + [65535] * 9, -1, -1, -1, 80), v1)]


def test_mavlink_crc_is_pymavlinks():
    rng = random.Random(1)
    for n in (0, 1, 9, 40, 255, 300):
        data = bytes(rng.randrange(256) for _ in range(n))
        assert crc_mcrf4xx(data) == mavlink2.x25crc(bytearray(data)).crc


@pytest.mark.parametrize("v1", [False, True], ids=["mavlink2", "mavlink1"])
def test_frames_come_out_whole_with_their_header_fields(v1):
    frames = _telemetry(_encoder(sysid=7, compid=1), v1)
    out = FrameSplitter().split(b"".join(frames))
    assert [f.buf for f in out] == frames
    assert [f.get_type() for f in out] == ["HEARTBEAT", "ATTITUDE", "VFR_HUD", "GPS_RAW_INT", "BATTERY_STATUS"]
    assert [f.get_seq() for f in out] == [0, 1, 2, 3, 4]
    assert {(f.get_srcSystem(), f.get_srcComponent()) for f in out} == {(7, 1)}
    assert {f.header_len for f in out} == {6 if v1 else 10}


def test_garbage_between_frames_is_skipped_and_a_false_start_marker_does_not_swallow_a_frame():
    frames = _telemetry(_encoder())
    rng = random.Random(3)
    garbage = [bytes(rng.randrange(256) for _ in range(rng.randrange(1, 40))) for _ in frames]
    # a start marker in the garbage whose length field would take in the next real frame
    garbage[2] = b"\x00\xfd\x08\x00" + garbage[2]
    garbage[3] = b"\xfe\x03\x11" + garbage[3]
    stream = b"".join(g + f for g, f in zip(garbage, frames))
    sp = FrameSplitter()
    out = [f.buf for f in sp.split(stream)]
    # a start marker in garbage whose length runs past the data read so far holds what follows
    # until the link brings enough bytes to check it (as pymavlink's parser does); a live link does
    more = _telemetry(_encoder()) * 3
    out += [f.buf for f in sp.split(b"".join(more))]
    assert out == frames + more
    assert sp.bad_crc >= 1 and sp.skipped_bytes > sum(map(len, garbage)) - 10


def test_a_frame_split_across_reads_is_completed_by_the_next_read_at_every_cut():
    frames = _telemetry(_encoder())
    stream = b"".join(frames)
    for cut in range(1, len(stream)):
        sp = FrameSplitter()
        first = sp.split(stream[:cut])
        second = sp.split(stream[cut:])
        assert [f.buf for f in first + second] == frames, cut
    sp = FrameSplitter()   # and one byte per read
    assert [f.buf for b in stream for f in sp.split(bytes([b]))] == frames


def test_signed_frames_keep_their_signature_and_unknown_flags_are_dropped():
    mav = _encoder(key=KEY, timestamp=3_000_000_000)
    frames = _telemetry(mav)
    assert all(f[2] & 1 and len(f) == 10 + f[1] + 2 + 13 for f in frames)
    out = FrameSplitter().split(b"".join(frames))
    assert [f.buf for f in out] == frames
    bad = bytearray(frames[1])
    bad[2] |= 0x02   # an incompat flag nobody knows: the frame must not be used
    sp = FrameSplitter()
    # what follows on a live link completes any false frame the bad one's bytes start
    more = _telemetry(mav) * 3
    out = sp.split(bytes(bad) + frames[2]) + sp.split(b"".join(more))
    assert [f.buf for f in out] == [frames[2]] + more
    assert sp.bad_flags == 1


def test_a_bad_crc_drops_the_frame_and_the_next_one_comes_through():
    frames = _telemetry(_encoder())
    bad = bytearray(frames[1])
    bad[12] ^= 0x40   # one bit of ATTITUDE's payload
    sp = FrameSplitter()
    out = sp.split(frames[0] + bytes(bad) + frames[2])
    assert [f.get_type() for f in out] == ["HEARTBEAT", "VFR_HUD"]
    assert sp.bad_crc == 1


def test_target_fields_of_an_undecoded_frame_are_read_from_its_payload():
    mav = _encoder()
    f = FrameSplitter().split(_frame(mav, mav.mission_request_int_encode(255, 191, 3, 0)))[0]
    assert (f.target_system, f.target_component) == (255, 191)
    f = FrameSplitter().split(_frame(mav, mav.vfr_hud_encode(1, 1, 0, 0, 0, 0)))[0]
    assert getattr(f, "target_system", None) is None
    # MAVLink 2 cuts trailing zero bytes: a target of 0 at the end of the payload is not on the wire
    f = FrameSplitter().split(_frame(mav, mav.mission_request_list_encode(255, 0, 0)))[0]
    assert f.payload_len < 4 and (f.target_system, f.target_component) == (255, 0)


def _same(a, b) -> bool:
    """Field values equal, NaN to NaN (random payload bytes make NaN floats)."""
    if isinstance(a, float) and isinstance(b, float):
        return a == b or (a != a and b != b)
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return type(a) is type(b) and len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    return type(a) is type(b) and a == b


def _state(m) -> dict:
    d = dict(vars(m))
    d["_header"] = dict(vars(d["_header"]))
    return d


@pytest.mark.parametrize("v1", [False, True], ids=["mavlink2", "mavlink1"])
def test_the_links_decoder_builds_pymavlinks_message_for_every_message_of_the_dialect(v1):
    """``framing.decode`` against ``MAVLink.decode`` on the same frames: every attribute of the
    message and of its header, for every message id (random payloads, cut short as MAVLink 2
    cuts trailing zeros, signed frames on a link without a key), and the same signing count."""
    rng = random.Random(5)
    sender = _encoder(sysid=3, compid=1)
    signer = _encoder(sysid=3, compid=1, key=KEY, timestamp=3_000_000_000)
    ours, ref = mavlink2.MAVLink(None), mavlink2.MAVLink(None)
    checked = 0
    for msgid, cls in sorted(mavlink2.mavlink_map.items()):
        if v1 and msgid > 255:
            continue
        for case in range(4):
            size = cls.unpacker.size
            payload = bytes(rng.randrange(256) for _ in range(size))
            if case == 1:      # zeros at the end: cut on a MAVLink 2 wire
                payload = (payload[:rng.randrange(1, size + 1)] + bytes(size))[:size]
            elif case == 2 and v1:    # a sender whose dialect has fewer (extension) fields
                payload = payload[:rng.randrange(1, size + 1)]
            elif case == 2:           # one whose dialect has more
                payload = (payload + bytes(rng.randrange(1, 256) for _ in range(3)))[:255]
            mav = signer if case == 3 and not v1 else sender
            # the wire bytes of this payload: pymavlink's own framing of it
            frame = bytes(mavlink2.MAVLink_message._pack(_Raw(msgid, cls), mav, cls.crc_extra, payload,
                                                         force_mavlink1=v1))
            mav.seq = (mav.seq + 1) % 256
            split = FrameSplitter().split(frame)
            assert len(split) == 1, (cls.msgname, case)
            want, got = ref.decode(bytearray(frame)), decode(ours, split[0])
            a, b = _state(got), _state(want)
            assert a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a), (cls.msgname, case)
            checked += 1
    assert ours.signing.sig_count == ref.signing.sig_count
    assert checked > 4 * 200 if not v1 else checked > 4 * 150


class _Raw(mavlink2.MAVLink_message):
    """Just enough of a message for pymavlink's ``_pack`` to frame a payload given as bytes."""

    def __init__(self, msgid, cls):
        super().__init__(msgid, cls.msgname)


def test_the_decoded_set_covers_every_message_the_companion_reads():
    """The table is the union of the ones next to the readers; each reader's type names must be in it."""
    read = set()
    for fn in (Telemetry.observe, Operator.on_autopilot, Operator.outgoing):
        read |= {n for n in re.findall(r'"([A-Z][A-Z0-9_]+)"', inspect.getsource(fn))
                 if hasattr(mavlink2, f"MAVLINK_MSG_ID_{n}")}
    assert {"ATTITUDE", "GPS_RAW_INT", "SERVO_OUTPUT_RAW", "MISSION_CURRENT", "PARAM_VALUE"} <= read
    link = AutopilotLink("udpin:127.0.0.1:0", WallClock())
    app = Companion(link, WallClock(), load_vehicle("mu_asv"), load_controller("mu_asv_station"), _mission())
    assert read <= app.decoded_messages
    assert {"ATTITUDE", "SYSTEM_TIME", "GLOBAL_POSITION_INT", "HEARTBEAT"} <= app.decoded_messages
    assert mavlink2.MAVLINK_MSG_ID_VFR_HUD not in link.decode_ids


def _mission():
    return parse_mission({"name": "t", "steps": [{"duration_s": 10, "hold": "here", "heading_deg": 0}]}, "<t>")


def _read_tlog(path) -> list[bytes]:
    data, out, i = path.read_bytes(), [], 0
    while i < len(data):
        i += 8   # the timestamp
        n = (10 + data[i + 1] + 2 + (13 if data[i + 2] & 1 else 0)) if data[i] == 0xFD else 6 + data[i + 1] + 2
        out.append(data[i:i + n])
        i += n
    return out


@pytest.mark.integration
@pytest.mark.parametrize("signed", [False, True], ids=["unsigned", "signed"])
def test_over_udp_unread_messages_reach_the_gcs_and_tlog_byte_exact_and_read_ones_decode_as_pymavlink(tmp_path, signed):
    clock = WallClock()
    ap_port, gcs_port = free_udp_port(), free_udp_port()
    link = AutopilotLink(f"udpin:127.0.0.1:{ap_port}", clock, tlog=tmp_path / "c.tlog",
                         signing_key=KEY if signed else None)
    assert link.open()
    gcs_sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    gcs_sock.bind(("127.0.0.1", gcs_port))
    gcs_sock.settimeout(0.05)
    gcs = GcsLink(f"udpout:127.0.0.1:{gcs_port}")
    autopilot = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    app = Companion(link, clock, load_vehicle("mu_asv"), load_controller("mu_asv_station"), _mission(), gcs=gcs)
    try:
        # encoded in the order they are sent: a signed stream's timestamps must go forward.  The
        # damaged frame's bytes are searched again for a start; one in its (time-dependent)
        # signature claiming more bytes than follow would hold the rest until the link brings more
        # (tested above): draw the timestamps again until none does, so the case is the one meant
        for _ in range(20):
            mav = _encoder(key=KEY if signed else None)
            hb, att = _telemetry(mav)[:2]
            bad = bytearray(_frame(mav, mav.attitude_encode(99, 0.5, 0.5, 0.5, 0, 0, 0)))
            bad[14] ^= 0x01                                   # a read message with a bad CRC: dropped
            vfr = _frame(mav, mav.vfr_hud_encode(1.2, 1.3, 87, 40, 0.0, 0.0))
            to_us = _frame(mav, mav.mission_request_int_encode(255, 191, 0, 0))   # addressed to the companion
            gps, batt = _telemetry(mav)[3:]
            frames = [hb, att, vfr, gps, batt]
            # a MAVLink 1 ATTITUDE (unsigned by nature: with a key it is refused, as pymavlink refuses it)
            v1 = _telemetry(_encoder(sysid=1), v1=True)[1]
            # one datagram carries garbage, the first frames and half of the VFR_HUD; the next the rest
            stream = b"\x55\xaa" + hb + att + bytes(bad) + vfr + to_us + gps + batt + v1
            if len(FrameSplitter().split(stream)) == 7:   # all but the damaged one, v1 included
                break
        cut = stream.index(frames[2]) + 7
        for part in (stream[:cut], stream[cut:]):
            autopilot.sendto(part, ("127.0.0.1", ap_port))
        decoded, deadline = [], clock.wall() + 3.0
        while len(decoded) < (3 if signed else 4) and clock.wall() < deadline:
            decoded += app._pump()
            clock.sleep(0.01)
        forwarded = []
        try:
            while True:
                forwarded.append(gcs_sock.recv(65536))
        except socket.timeout:
            pass
    finally:
        link.close()
        gcs.close()
        gcs_sock.close()
        autopilot.close()
    # read messages: decoded, with pymavlink's own fields
    read = [frames[0], frames[1], frames[3]] + ([] if signed else [v1])
    assert [m.get_type() for m in decoded] == ["HEARTBEAT", "ATTITUDE", "GPS_RAW_INT"] + ([] if signed else ["ATTITUDE"])
    ref = mavlink2.MAVLink(None)
    if signed:
        ref.signing.secret_key = KEY
    ref.robust_parsing = True
    want = ref.parse_buffer(b"".join(read))
    assert [m.to_dict() for m in decoded] == [m.to_dict() for m in want]
    assert [bytes(m.get_msgbuf()) for m in decoded] == read
    assert decoded[1].yaw == pytest.approx(1.5) and decoded[2].lat == 350000000
    # the others: not decoded, passed on exactly as they came; the one addressed to us is not
    # passed on; the bad one nowhere
    good = [frames[0], frames[1], frames[2], to_us, frames[3], frames[4]] + ([] if signed else [v1])
    assert b"".join(forwarded) == b"".join(f for f in good if f is not to_us)
    assert _read_tlog(tmp_path / "c.tlog") == good
    assert link.last_heartbeat is not None and link.target_system == 1
    if signed:
        assert (link.mav.signing.goodsig_count, link.mav.signing.badsig_count) == (6, 0)


@pytest.mark.integration
def test_with_a_signing_key_an_unsigned_or_wrongly_signed_unread_frame_is_not_routed(tmp_path):
    clock = WallClock()
    port = free_udp_port()
    link = AutopilotLink(f"udpin:127.0.0.1:{port}", clock, tlog=tmp_path / "c.tlog", signing_key=KEY)
    assert link.open()
    link.decode_only({"ATTITUDE"})
    sender = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        good = _telemetry(_encoder(key=KEY))[2]                  # VFR_HUD, signed with the key
        other = _encoder(key=bytes(32))
        other.signing.timestamp += 1000                          # newer, so refused for its key alone
        wrong = _telemetry(other)[2]                             # signed with another key
        unsigned = _telemetry(_encoder())[4]                      # BATTERY_STATUS, not signed
        sender.sendto(good + wrong + unsigned, ("127.0.0.1", port))
        deadline = clock.wall() + 3.0
        seen = []
        while not seen and clock.wall() < deadline:
            link.poll()
            seen = list(link.frames)
            clock.sleep(0.01)
    finally:
        link.close()
        sender.close()
    assert [f.get_msgbuf() for f in seen] == [good] and isinstance(seen[0], RawFrame)
    assert _read_tlog(tmp_path / "c.tlog") == [good]
    s = link.mav.signing   # pymavlink's counters, as its decoder keeps them
    assert (s.badsig_count, s.goodsig_count) == (1, 1)
