"""The RC override's and the heartbeat's fast pack (``framing.FastPack``) gives pymavlink's bytes:
sequence numbers, MAVLink 2's trailing-zero cut, and a signed link signed by pymavlink;
``MAVLink.send`` numbers it and the .tlog copy is right."""
import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from companion.runtime.output import RcOverrideMessage

CASES = [[1500, 65535, 1620, 65535, 65535, 65535, 65535, 65535] + [0] * 10,         # ch1-8 only: ch9-18 cut
         [65535] * 8 + [1600, 1600, 1500] + [0] * 7,
         [0] * 8 + [65534] * 10,                                                   # the release
         [0] * 18]                                                                 # all zero: one byte stays


class _Wire:
    def __init__(self):
        self.sent = []

    def write(self, b):
        self.sent.append(bytes(b))


@pytest.mark.parametrize("values", CASES)
def test_fast_pack_is_pymavlinks_frame_and_sequence(values):
    ours, ref = _Wire(), _Wire()
    a = mavlink2.MAVLink(ours, srcSystem=255, srcComponent=191)
    b = mavlink2.MAVLink(ref, srcSystem=255, srcComponent=191)
    for seq in range(258):          # wraps the sequence number
        msg = RcOverrideMessage(1, 1, *values)
        a.send(msg)
        b.send(b.rc_channels_override_encode(1, 1, *values))
        assert bytes(msg.get_msgbuf()) == ours.sent[-1]   # what the link's .tlog copy writes
    assert ours.sent == ref.sent
    parsed = mavlink2.MAVLink(None).parse_buffer(ours.sent[5])[0]
    assert [getattr(parsed, f"chan{i}_raw") for i in range(1, 19)] == values and parsed.get_seq() == 5


def test_a_signed_link_gets_pymavlinks_signed_frame():
    key = bytes(range(32))
    wire = _Wire()
    mav = mavlink2.MAVLink(wire, srcSystem=255, srcComponent=191)
    mav.signing.secret_key, mav.signing.sign_outgoing, mav.signing.timestamp = key, True, 10_000
    mav.send(RcOverrideMessage(1, 1, *CASES[0]))
    frame = wire.sent[0]
    assert frame[2] & 1 and len(frame) == 10 + frame[1] + 2 + 13
    rx = mavlink2.MAVLink(None)
    rx.signing.secret_key = key
    m = rx.parse_buffer(frame)[0]
    assert m.get_type() == "RC_CHANNELS_OVERRIDE" and m._signed and rx.signing.goodsig_count == 1


def test_the_backends_refilled_message_is_the_frame_a_new_one_would_be():
    """The backend refills one RC_CHANNELS_OVERRIDE each tick: frame for frame what a message
    built afresh from the tick's values gives, a release in between included."""
    import random

    from companion.runtime.output import AutopilotParams, RcOverrideBackend

    params = AutopilotParams({"SERVO1_FUNCTION": 73, "SERVO2_FUNCTION": 74, "SERVO3_FUNCTION": 54})
    backend = RcOverrideBackend((1, 2, 3), params, "boat")
    ours, ref = _Wire(), _Wire()
    a = mavlink2.MAVLink(ours, srcSystem=255, srcComponent=191)
    b = mavlink2.MAVLink(ref, srcSystem=255, srcComponent=191)
    rng = random.Random(2)
    for tick in range(300):
        pwm = tuple(rng.uniform(1100.0, 1900.0) for _ in range(3))
        release = tick % 97 == 50
        for m in backend.release(a, 7) if release else backend.messages(a, 7, pwm):
            a.send(m)
        values = [65535] * 8 + [0] * 10      # the tick's message as built afresh
        for ch, v in backend._channels(pwm).items():
            values[ch - 1] = 0 if release else int(v)
        b.send(RcOverrideMessage(7, 1, *values))
    assert ours.sent == ref.sent
    assert {i for i, v in enumerate(values, 1) if v != (65535 if i <= 8 else 0)} == {1, 3, 4}


def test_the_links_heartbeat_is_pymavlinks_frame_and_sequence():
    from companion.runtime.link import HeartbeatMessage

    ours, ref = _Wire(), _Wire()
    a = mavlink2.MAVLink(ours, srcSystem=255, srcComponent=191)
    b = mavlink2.MAVLink(ref, srcSystem=255, srcComponent=191)
    beat = HeartbeatMessage()   # one message, sent again every second
    for _ in range(258):
        a.send(beat)
        b.send(b.heartbeat_encode(mavlink2.MAV_TYPE_ONBOARD_CONTROLLER, mavlink2.MAV_AUTOPILOT_INVALID, 0, 0,
                                  mavlink2.MAV_STATE_ACTIVE))
        assert bytes(beat.get_msgbuf()) == ours.sent[-1]
    assert ours.sent == ref.sent


def test_fast_pack_refuses_a_message_with_arrays():
    from companion.runtime.framing import FastPack

    with pytest.raises(TypeError, match="plain fields"):
        class Battery(FastPack, mavlink2.MAVLink_battery_status_message):
            pass
