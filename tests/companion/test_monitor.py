"""The control monitor on simulated time: spinning, overspeed and a sea that cannot be held."""
import math

from companion.monitor import MonitorParams, MonitorState, OnCannotHold, watch

DT = 0.02


def _run(seconds, p=MonitorParams(), yaw_rate=0.0, surge=0.0, surge_sp=None, error=None, limited=False,
         bearing=None, s=None):
    s = s or MonitorState()
    first_fault = first_warning = None
    v = None
    for k in range(int(seconds / DT)):
        t = k * DT
        e = error(t) if callable(error) else error
        r = yaw_rate(t) if callable(yaw_rate) else yaw_rate
        u = surge(t) if callable(surge) else surge
        u_sp = surge_sp(t) if callable(surge_sp) else surge_sp
        s, v = watch(s, p, t, r, u, u_sp, e, limited, bearing)
        if v.faults and first_fault is None:
            first_fault = (t, v.faults)
        if v.warning and first_warning is None:
            first_warning = (t, v.warning)
    return s, v, first_fault, first_warning


def test_a_sustained_spin_is_a_fault_within_its_filter_and_time():
    # 90 deg/s against a 60 deg/s limit: the 1 s mean passes 60 after ln(3) = 1.1 s, then 1 s more
    _, _, fault, _ = _run(5.0, yaw_rate=math.radians(90))
    t, faults = fault
    assert 2.0 < t < 2.3 and faults[0].startswith("spinning: yaw rate +79 deg/s for 1.0 s (limit 60)")


def test_wave_yaw_swinging_both_ways_is_not_a_spin():
    _, _, fault, _ = _run(30.0, yaw_rate=lambda t: math.radians(80) * math.sin(2 * math.pi * t / 2.7))
    assert fault is None


def test_overspeed_against_the_set_point():
    _, _, fault, _ = _run(10.0, surge=4.0, surge_sp=2.0)       # the identified-model runaway of issue 11
    t, faults = fault
    assert 2.0 < t < 3.5 and "overspeed: " in faults[0] and "set-point of 2.0 m/s" in faults[0]
    assert _run(10.0, surge=2.9, surge_sp=2.0)[2] is None        # within half the set-point


def test_coasting_down_to_a_stop_is_not_an_overspeed():
    """A step from 2 m/s to 0 on a lagged drive: the speed decays over ~10 s (above the 0.5 m/s
    margin for 7 s) but never stops falling; a boat held at 1.5 m/s against 0 is a fault."""
    assert _run(20.0, surge=lambda t: 2.0 * math.exp(-t / 5.0), surge_sp=0.0)[2] is None
    t, faults = _run(20.0, surge=lambda t: max(1.5, 2.0 * math.exp(-t / 5.0)), surge_sp=0.0)[2]
    assert 6.0 < t < 9.0 and "set-point of 0.0 m/s" in faults[0]   # 2 s after its low-passed speed stops falling (7.9 s)


def test_cannot_hold_station_warns_then_acts_as_the_file_says():
    drift = lambda t: ("position", 5.5 + 0.2 * t)                 # noqa: E731  growing, actuators limited
    for action in OnCannotHold:
        p = MonitorParams(on_cannot_hold=action)
        _, v, fault, warning = _run(8.0, p, error=drift, limited=True, bearing=math.radians(100))
        t, text = warning
        assert 4.9 < t < 5.1 and text.startswith("cannot hold: 6.5 m off the point")
        assert (fault is not None) == (action is OnCannotHold.STOP)
        into = v.heading_override_rad is not None and abs(v.heading_override_rad - math.radians(100)) < 1e-12
        assert into == (action is OnCannotHold.INTO_WIND)


def test_an_error_that_shrinks_or_free_actuators_are_not_cannot_hold():
    shrinking = lambda t: ("position", 9.0 - 0.2 * t)             # noqa: E731
    assert _run(10.0, error=shrinking, limited=True)[3] is None
    assert _run(10.0, error=("position", 6.0), limited=False)[3] is None
    assert _run(10.0, error=("heading", math.radians(10)), limited=True)[3] is None   # under 20 deg


def test_a_lower_set_point_is_no_overspeed_while_the_drive_comes_down_but_a_runaway_is():
    """1 -> 0.5 m/s at 10 s on the mu_asv (drive lag 13.6 s): still at 1.0-1.02 m/s 5 s later, only
    slowly falling (seen on the real firmware through the bridge: aborted 'overspeed: 1.0 m/s
    against 0.5'); the same step with the boat speeding up to 1.6 m/s is a runaway."""
    sp = lambda t: 1.0 if t < 10.0 else 0.5
    coast = lambda t: 1.02 if t < 15.0 else max(0.5, 1.02 - 0.03 * (t - 15.0))
    assert _run(60.0, surge=coast, surge_sp=sp)[2] is None
    t, faults = _run(60.0, surge=lambda t: 1.0 if t < 10.0 else min(1.8, 1.0 + 0.2 * (t - 10.0)), surge_sp=sp)[2]
    assert 10.0 < t < 17.0 and "overspeed: " in faults[0], (t, faults)
