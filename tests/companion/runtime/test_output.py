"""Output backends invert ArduPilot's RC mapping: what they send is what the SITL's mixer drives."""
import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from companion.runtime.output import (AutopilotParams, ManualControlBackend, OutputConfigError,
                                      RcOverrideBackend, RcPassthroughBackend, ServoBackend)
from tests.sitl.autopilot.harness import ready_to_drive, run

MAV = mavlink.MAVLink(None, srcSystem=255, srcComponent=191)


def _params(ap):
    return AutopilotParams({n: ap.params[n] for n in ap.params.names()})


@pytest.mark.parametrize("vehicle,pwm", [("mu_asv", (1700.0, 1620.0, 1440.0)), ("touristant", (1800.0, 1350.0)),
                                         ("otter", (1250.0, 1750.0))])
def test_rc_override_lands_on_the_servo_outputs(vehicle, pwm):
    ap, link, gcs = ready_to_drive(vehicle)
    backend = RcOverrideBackend(tuple(range(1, len(pwm) + 1)), _params(ap), ap.vehicle.frame)
    for m in backend.messages(MAV, 1, pwm):
        gcs.send(m)
    run(ap, 0.05)
    assert ap.outputs[:len(pwm)] == pytest.approx(list(pwm), abs=1.5)
    for m in backend.release(MAV, 1):
        gcs.send(m)
    assert not ap.rc.any_override()


def test_sub_channels():
    ap, link, gcs = ready_to_drive("auv_2dof")
    backend = RcOverrideBackend((1, 2), _params(ap), "sub")
    msgs = backend.messages(MAV, 1, (1650.0, 1420.0))
    assert msgs[0].chan5_raw == 1650 and msgs[0].chan2_raw == 1420
    gcs.send(msgs[0])
    run(ap, 0.05)
    assert ap.outputs[:2] == [1650, 1420]


def test_release_values_for_high_channels():
    ap, link, gcs = ready_to_drive("mu_asv")
    for n in (1, 2, 3):
        ap.params.set(f"SERVO{n}_FUNCTION", 58 + n)  # RCIN9..11
    backend = RcPassthroughBackend((1, 2, 3), _params(ap), "boat")
    msg = backend.messages(MAV, 1, (1600.0, 1600.0, 1500.0))[0]
    assert (msg.chan9_raw, msg.chan10_raw, msg.chan11_raw) == (1600, 1600, 1500)
    rel = backend.release(MAV, 1)[0]
    assert (rel.chan9_raw, rel.chan10_raw, rel.chan11_raw) == (65534, 65534, 65534)
    assert rel.chan1_raw == 65535  # untouched low channels are left alone


def test_backends_refuse_what_ardupilot_would_not_do():
    ap, link, gcs = ready_to_drive("mu_asv")
    with pytest.raises(OutputConfigError, match="SERVOn_FUNCTION 0"):
        ServoBackend((1, 2, 3), _params(ap), "boat")
    with pytest.raises(OutputConfigError, match="51..66"):
        RcPassthroughBackend((1, 2, 3), _params(ap), "boat")


def test_servo_and_manual_control_paths_drive_the_sitl():
    ap, link, gcs = ready_to_drive("mu_asv")
    for n in (1, 2, 3):
        ap.params.set(f"SERVO{n}_FUNCTION", 0)
    backend = ServoBackend((1, 2, 3), _params(ap), "boat")
    for m in backend.messages(MAV, 1, (1610.0, 1620.0, 1390.0)):
        gcs.send(m)
    run(ap, 0.05)
    assert ap.outputs[:3] == [1610, 1620, 1390]
    ap2, link2, gcs2 = ready_to_drive("otter")
    mc = ManualControlBackend((1, 2), _params(ap2), "boat")
    for m in mc.messages(MAV, 1, (1700.0, 1700.0)):
        gcs2.send(m)
    run(ap2, 0.05)
    assert ap2.outputs[:2] == pytest.approx([1700, 1700], abs=3)
