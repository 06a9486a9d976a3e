"""Allocation against the vehicle geometry and the inverse thruster curves."""
import pytest

from companion.allocation import ForceAllocator, PatternAllocator, inverse_curve
from companion.cli import load_vehicle_any
from companion.config.vehicle import VEHICLE_DIR, load_vehicle
from sitl.actuators import interp_scalar, thrust_table


@pytest.mark.parametrize("volts", [12.0, 14.8, 18.0])
def test_inverse_t200_curve_inverts_the_plants_forward_curve(volts):
    a = load_vehicle("mu_asv").actuators[0]
    inv, fwd = inverse_curve(a, volts), thrust_table(a, volts)
    for thrust in (-inv.max_reverse_n + 0.1, -5.0, -0.2, 0.2, 3.0, 25.0, inv.max_forward_n - 0.1):
        assert interp_scalar(inv.pwm(thrust), *fwd) == pytest.approx(thrust, rel=1e-6, abs=1e-6)
    assert inv.pwm(0.0) == 1500.0
    assert inv.pwm(0.01) >= 1536.0 and inv.pwm(-0.01) <= 1464.0  # the dead band is jumped


def test_otter_skid_allocation_is_exact_and_reports_limits():
    v = load_vehicle("otter")
    alloc = ForceAllocator(v)
    res, state = alloc.allocate((40.0, 0.0, 5.0, 0.0), ("X", "N"), 1.0, alloc.initial_state(), 0.02)
    left, right = res.outputs
    assert left + right == pytest.approx(40.0, rel=1e-6)
    assert 0.395 * (left - right) == pytest.approx(5.0, rel=1e-6)
    assert res.limits == {"X": 0, "Y": 0, "N": 0, "K": 0}
    res, _ = alloc.allocate((500.0, 0.0, 0.0, 0.0), ("X", "N"), 1.0, state, 0.02)
    assert res.limits["X"] == 1 and max(res.outputs) == pytest.approx(48.0)


def test_saturated_skid_turn_keeps_the_thrust_and_half_the_steering():
    """X 60 N with N 100 N m on the otter (2 x 48 N ahead, 37 N astern, arms 0.395 m: 38 N m of
    yaw either way): clipping each thruster alone (priority 1) leaves 11 N of thrust; ArduPilot's
    MOT_STR_THR_MIX-like default 0.5 keeps the thrust and half the steering authority."""
    v = load_vehicle("otter")
    authority = 0.395 * 2 * 37.0   # either way: each thruster to its smaller limit
    yaw_first, _ = ForceAllocator(v, steering_priority=1.0).allocate((60.0, 0.0, 100.0, 0.0), ("X", "N"), 1.0,
                                                                    ForceAllocator(v).initial_state(), 0.02)
    left, right = yaw_first.outputs
    assert (left, right) == (pytest.approx(48.0), pytest.approx(-37.0))   # all differential, 11 N ahead
    mixed, _ = ForceAllocator(v).allocate((60.0, 0.0, 100.0, 0.0), ("X", "N"), 1.0,
                                          ForceAllocator(v).initial_state(), 0.02)
    left, right = mixed.outputs
    assert 0.395 * (left - right) == pytest.approx(0.5 * authority, rel=1e-6)   # the floor: half the authority
    assert left == pytest.approx(48.0) and left + right > 58.0   # the thrust cut only as far as the floor needs
    assert mixed.limits["N"] == 1                                # the yaw loop's integral freezes
    # a turn that fits beside the thrust is not cut
    small, _ = ForceAllocator(v).allocate((60.0, 0.0, 5.0, 0.0), ("X", "N"), 1.0, ForceAllocator(v).initial_state(),
                                          0.02)
    assert 0.395 * (small.outputs[0] - small.outputs[1]) == pytest.approx(5.0, rel=1e-6)


def test_mu_asv_slow_mains_serve_surge_and_the_bow_yaws():
    v = load_vehicle("mu_asv")
    alloc = ForceAllocator(v, response_time_s=2.0, sway_weight=0.05)
    state = alloc.initial_state()
    for _ in range(2000):  # 40 s: the modelled main thrust settles
        res, state = alloc.allocate((10.0, 0.0, 3.0, 0.0), ("X", "N"), 0.0, state, 0.02)
    port, stbd, bow = state.thrust
    assert port == pytest.approx(stbd, abs=1e-6)          # no slow differential
    assert port + stbd == pytest.approx(10.0, rel=1e-3)
    assert 0.85 * bow == pytest.approx(3.0, rel=1e-3)


def test_rudder_effectiveness_grows_with_speed():
    v = load_vehicle("touristant")
    alloc = ForceAllocator(v)
    slow, _ = alloc.allocate((0.0, 0.0, 100.0, 0.0), ("X", "N"), 2.0, alloc.initial_state(), 0.02)
    fast, _ = alloc.allocate((0.0, 0.0, 100.0, 0.0), ("X", "N"), 4.0, alloc.initial_state(), 0.02)
    assert fast.outputs[1] == pytest.approx(slow.outputs[1] / 4.0, rel=1e-6)  # u|u|
    assert slow.outputs[1] > 0  # positive moment: rudder angle positive (starboard turn)


def test_pattern_allocator_for_identified_boats():
    v = load_vehicle_any(str(VEHICLE_DIR / "mu_asv_identified.yaml"))
    res = PatternAllocator(v).allocate({"surge": 0.25, "yaw": -2.0})
    assert res.pwm_us == (1600.0, 1600.0, 1100.0)
    assert res.limits == {"surge": 0, "yaw": -1}


def test_the_auv_fins_lag_is_modelled_and_led_apart_from_the_propeller():
    """auv_2dof: roll fins 0.1 s, propeller 0.15 s.  The fins' moment arrives through their lag
    (as the plant's does), so the observers see what acts; fin_response_time_s leads the fins
    alone: led to one 20 ms tick, a 0.5 N m step is 91 % there after a tick (1 - exp(-0.2) = 18 %
    unled; the lead is clipped to the fins' 5 N m) and the propeller's 10 N is not overdriven."""
    import math
    v = load_vehicle("auv_2dof")
    tau, dofs = (10.0, 0.0, 0.0, 0.5), ("X", "K")
    plain, _ = ForceAllocator(v).allocate(tau, dofs, 1.5, ForceAllocator(v).initial_state(), 0.02)
    assert plain.applied["K"] == pytest.approx(0.5 * (1 - math.exp(-0.2)), rel=1e-6)
    assert plain.outputs == (pytest.approx(10.0), pytest.approx(0.5))
    led, _ = ForceAllocator(v, fin_response_time_s=0.02).allocate(tau, dofs, 1.5, ForceAllocator(v).initial_state(),
                                                                  0.02)
    assert led.outputs == (pytest.approx(10.0), pytest.approx(5 * 0.5))   # lag / response = 5 on the fins only
    assert led.applied["K"] == pytest.approx(0.5 * 5 * (1 - math.exp(-0.2)), rel=1e-6)   # 0.45 N m
    assert led.applied["X"] == pytest.approx(plain.applied["X"])


def test_pattern_allocators_float_offsets_are_its_array_offsets_bit_for_bit():
    """The per-tick float path (``_offsets``) against ``offsets_us`` (numpy, for candidate arrays)."""
    import random

    import numpy as np

    v = load_vehicle_any("mu_asv_identified")
    alloc = PatternAllocator(v)
    rng = random.Random(4)
    for _ in range(2000):
        gains = {axis: rng.uniform(-1.6, 1.6) for axis in ("surge", "yaw") if rng.random() < 0.9}
        if rng.random() < 0.05:
            gains[next(iter(gains), "surge")] = rng.choice([-0.0, 0.0, 1.0, -1.0, float("nan")])
        ours = np.array(alloc._offsets(gains))
        ref = np.array([float(o) for o in alloc.offsets_us(gains)])
        assert np.array_equal(ours, ref, equal_nan=True) and np.array_equal(np.signbit(ours), np.signbit(ref))


def _bow_outputs(demand_s: float, yaw_moments_n_m, start_s: float = 0.0) -> list[float]:
    """The mu_asv's bow thrust over a sequence of yaw-moment commands (2 % dead zone, no lead)."""
    alloc = ForceAllocator(load_vehicle("mu_asv"), response_time_s=2.0, sway_weight=0.05, dead_zone=0.02,
                           dead_zone_demand_s=demand_s, dead_zone_start_s=start_s)
    state, out = alloc.initial_state(), []
    for n_n_m in yaw_moments_n_m:
        res, state = alloc.allocate((0.0, 0.0, n_n_m, 0.0), ("X", "N"), 0.0, state, 0.02)
        out.append(res.outputs[2])
    return out


def test_a_steady_small_need_under_the_dead_zone_is_given_and_the_noise_is_not():
    bow = ForceAllocator(load_vehicle("mu_asv"), dead_zone=0.02)
    zone_n = float(bow.dead_zone[2])              # 2 % of the bow T200's weaker (reverse) thrust
    steady = [0.6 * zone_n * 0.85] * 100          # 0.6 of the zone, as a yaw moment (the bow's arm 0.85 m)
    # without the demand filter the need is dropped for as long as it lasts: the loop must let its
    # error grow until the command passes the zone's edge, and then pulses across it
    assert max(abs(x) for x in _bow_outputs(0.0, steady)) == 0.0
    given = _bow_outputs(0.3, steady)
    assert given[-1] == pytest.approx(0.6 * zone_n, rel=1e-3)   # its low-pass is past half the zone
    # from 0.3 ln(6) = 0.54 s on (27 ticks): the low-pass of 0.6 passes 0.5
    assert given[0] == 0.0 and given[26] == 0.0 and all(x > 0.0 for x in given[27:])
    # noise of the same size about zero (the sign changing every tick) stays dropped
    noise = [0.6 * zone_n * 0.85 * (-1) ** k for k in range(100)]
    assert max(abs(x) for x in _bow_outputs(0.3, noise)) == 0.0
    # a command past the zone is given at once, with or without the filter
    big = [3.0 * zone_n * 0.85] * 3
    at_once = _bow_outputs(0.3, big)[0]
    assert at_once == pytest.approx(_bow_outputs(0.0, big)[0]) and at_once == pytest.approx(3.0 * zone_n, rel=1e-3)


def test_a_neutral_thruster_starts_on_a_small_command_only_once_it_has_lasted():
    zone_n = float(ForceAllocator(load_vehicle("mu_asv"), dead_zone=0.02).dead_zone[2])
    small, large = 1.3 * zone_n * 0.85, 1.6 * zone_n * 0.85    # yaw moments: 1.3 and 1.6 zones of bow thrust
    # blips of one and two ticks (the noise lifting the led command past the zone) give no start
    blips = [small, 0.0, small, small, 0.0, -small, 0.0]
    assert _bow_outputs(0.0, blips, start_s=0.06) == [0.0] * 7
    assert _bow_outputs(0.0, blips)[0] == pytest.approx(1.3 * zone_n, rel=1e-3)   # without the wait: each a start
    # lasting three ticks (0.06 s at 50 Hz) it starts on the third, then runs without waiting again,
    # however small, until the command falls under the zone; then the next start waits once more
    seq = [small] * 4 + [1.1 * zone_n * 0.85] + [0.0] + [small] * 3
    out = _bow_outputs(0.0, seq, start_s=0.06)
    assert out[:2] == [0.0, 0.0] and out[2] == pytest.approx(1.3 * zone_n, rel=1e-3)
    assert out[4] == pytest.approx(1.1 * zone_n, rel=1e-3) and out[5] == 0.0
    assert out[6:8] == [0.0, 0.0] and out[8] == pytest.approx(1.3 * zone_n, rel=1e-3)
    # a command past 1.5 zones (a real need: the waves' yaw) starts it at once
    assert _bow_outputs(0.0, [large, 0.0, -large], start_s=0.06) == pytest.approx(
        [1.6 * zone_n, 0.0, -1.6 * zone_n], rel=1e-3)
