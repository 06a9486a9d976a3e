"""The safety state machine with injected time."""
import math

from companion import safety
from companion.safety import COMMAND, IDLE, NEUTRAL, RELEASE, Needs, Observed, SafetyParams, SafetyState, assess, step

P = SafetyParams(neutral_hold_s=0.3, resume="auto", resume_holdoff_s=2.0)


def _run(state, faults, t0, t1, dt=0.02):
    actions, events, t = [], [], t0
    while t < t1 - 1e-9:
        a, state, ev = step(state, t, faults, P)
        actions.append((round(t, 3), a))
        events += ev
        t += dt
    return state, actions, events


def test_fault_gives_neutral_then_release_then_resume_after_holdoff():
    s, acts, ev = _run(SafetyState(), (), 0.0, 1.0)
    assert acts[0][1] == COMMAND and s.state == "active"
    s, acts, ev = _run(s, ("autopilot heartbeat lost (1.6 s old)",), 1.0, 2.0)
    assert acts[0][1] == NEUTRAL
    first_release = next(t for t, a in acts if a == RELEASE)
    assert 1.3 - 1e-9 <= first_release <= 1.32
    assert [a for _, a in acts].count(RELEASE) == 1 and acts[-1][1] == IDLE
    assert ev[0].startswith("stop: autopilot heartbeat lost") and "overrides released" in ev
    s, acts, ev = _run(s, (), 2.0, 5.0)
    resume = next(t for t, a in acts if a == COMMAND)
    assert 4.0 - 1e-9 <= resume <= 4.02 and ev == ["resume: faults cleared"]


def test_hold_policy_stays_released():
    p = SafetyParams(resume="hold")
    s = SafetyState("active")
    for t in (0.0, 0.5, 1.0):
        a, s, _ = step(s, t, ("GPS fix lost",), p)
    for t in (2.0, 10.0, 100.0):
        a, s, _ = step(s, t, (), p)
        assert a == IDLE


def test_assess_lists_every_fault():
    faults = assess(P, Observed(heartbeat_age_s=math.inf, attitude_age_s=0.9, position_age_s=2.0, armed=True,
                                mode_owned=False, gps_fix_ok=False), Needs(position=True))
    assert faults == ("autopilot heartbeat lost (never seen)", "attitude stale (0.9 s old)",
                      "position stale (2.0 s old)", "GPS fix lost", "autopilot mode not ours")
    assert assess(P, Observed(0.1, 0.02, 5.0, armed=True, mode_owned=True), Needs(position=False)) == ()
    assert assess(P, Observed(0.1, 0.02, 0.1, armed=False, mode_owned=True), Needs(False)) == ("autopilot disarmed",)


def test_pilot_takeover_releases_at_once():
    s = SafetyState("active")
    a, s, ev = step(s, 1.0, (safety.pilot_takeover("RC6 2000 us"),), P)
    assert a == RELEASE and s.state == "released" and ev[-1] == "overrides released"


def test_geofence_circle_and_polygon():
    assert safety.geofence_breach(30.0, 40.0, 60.0) is None
    assert "50 m from home" in safety.geofence_breach(30.0, 40.0, 45.0)
    square = ((-10.0, -10.0), (-10.0, 10.0), (10.0, 10.0), (10.0, -10.0))
    assert safety.geofence_breach(0.0, 0.0, 0.0, square) is None
    assert safety.geofence_breach(0.0, 12.0, 0.0, square) == "geofence breached (outside the polygon)"
