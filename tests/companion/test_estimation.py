"""The navigation estimate: Kalman filter between 5 Hz fixes, ages, body velocities."""
import math

import numpy as np
import pytest

from companion.estimation import AttitudeObservation, GpsObservation, NavEstimate, lat_lon_to_ned, update

ORIGIN = (35.0, 139.8)


def _fix(t, north, east, speed, course_deg, fix=3):
    lat = ORIGIN[0] + math.degrees(north / 6378137.0)
    lon = ORIGIN[1] + math.degrees(east / (6378137.0 * math.cos(math.radians(ORIGIN[0]))))
    return GpsObservation(t, lat, lon, speed, course_deg, fix, 0.3)


def test_filter_tracks_a_constant_velocity_through_noisy_fixes_at_loop_rate():
    rng = np.random.default_rng(3)
    est, errs = NavEstimate(), []
    for k in range(1500):          # 30 s at 50 Hz, fixes at 5 Hz
        t = k * 0.02
        gps = []
        if k % 10 == 0:
            gps = [_fix(t, 1.5 * t + rng.normal(0, 0.3), 0.5 * t + rng.normal(0, 0.3),
                        math.hypot(1.5, 0.5) + rng.normal(0, 0.05), math.degrees(math.atan2(0.5, 1.5)))]
        att = [AttitudeObservation(t, 0.0, math.atan2(0.5, 1.5), 0.0, 0.0)]
        est = update(est, t, gps, att, origin=ORIGIN)
        if t > 10:
            errs.append((est.x[2] - 1.5, est.x[3] - 0.5, est.north_m - 1.5 * t))
    e = np.array(errs)
    assert np.sqrt(np.mean(e[:, 0] ** 2)) < 0.05 and np.sqrt(np.mean(e[:, 1] ** 2)) < 0.05
    assert np.sqrt(np.mean(e[:, 2] ** 2)) < 0.2      # better than one 0.3 m fix
    assert est.surge_m_s == pytest.approx(math.hypot(1.5, 0.5), abs=0.05) and abs(est.sway_m_s) < 0.05


def test_ages_and_lost_fix():
    est = update(NavEstimate(), 1.0, [_fix(1.0, 0, 0, 0, 0)], [AttitudeObservation(1.0, 0, 0, 0, 0)], origin=ORIGIN)
    assert est.position_age_s(1.5) == pytest.approx(0.5) and est.attitude_age_s(3.0) == pytest.approx(2.0)
    assert NavEstimate().position_age_s(5.0) == math.inf
    est = update(est, 2.0, [_fix(2.0, 5, 5, 0, 0, fix=1)], [], origin=ORIGIN)
    assert est.gps_fix_type == 1 and est.position_stamp_s == 1.0  # a no-fix report does not refresh position


def test_lat_lon_to_ned_round_trip():
    n, e = lat_lon_to_ned(ORIGIN[0] + 0.001, ORIGIN[1] + 0.001, ORIGIN)
    assert n == pytest.approx(111.32, abs=0.05) and e == pytest.approx(91.19, abs=0.05)


def test_the_fix_surge_is_unbiased_where_the_waves_swing_the_heading():
    """A hull at 1 m/s through the water, no sway, its heading swung +-15 deg at a 2 s wave
    period: its ground velocity turns with it.  The filter's velocity lags the turning and,
    rotated by the heading of the moment, reads the surge low on average; each fix's own velocity
    along the heading at that fix reads it as it is (the mu_asv's surge_measurement: gps_fix).
    Measured: filtered 0.972, fix 1.002 m/s."""
    rng = np.random.default_rng(5)
    est, filtered, fixed = NavEstimate(), [], []
    north = east = 0.0
    for k in range(3000):          # 60 s at 50 Hz, fixes at 5 Hz
        t = k * 0.02
        psi = math.radians(15.0) * math.sin(2 * math.pi * t / 2.0)
        north, east = north + 0.02 * math.cos(psi), east + 0.02 * math.sin(psi)
        gps = [_fix(t, north + rng.normal(0, 0.3), east + rng.normal(0, 0.3), 1.0 + rng.normal(0, 0.05),
                    math.degrees(psi))] if k % 10 == 0 else []
        est = update(est, t, gps, [AttitudeObservation(t, 0.0, psi, 0.0, 0.0)], origin=ORIGIN)
        if t > 10:
            filtered.append(est.surge_m_s)
            fixed.append(est.fix_surge_m_s)
    assert abs(np.mean(fixed) - 1.0) < 0.01, np.mean(fixed)
    assert np.mean(filtered) < 0.985, np.mean(filtered)


def test_the_surge_loop_reads_the_fix_only_where_the_controller_file_asks():
    from dataclasses import replace

    from companion.config.controller import load_controller
    from companion.profiles import _surge_measured
    est = replace(NavEstimate(x=(0.0, 0.0, 0.98, 0.0)), fix_surge_m_s=1.01)
    assert _surge_measured(load_controller("mu_asv_station"), est) == 1.01          # gps_fix
    assert _surge_measured(load_controller("otter_surge_heading"), est) == pytest.approx(0.98)   # filtered
    assert _surge_measured(load_controller("mu_asv_station"), replace(est, fix_surge_m_s=None)) == pytest.approx(0.98)


def _held_boat_estimate_std(accel_std_m_s2: float) -> tuple[float, float]:
    """A boat at rest, 0.6 m GPS noise (the campaign's x2) and 0.1 m/s on the velocity: the
    estimate's position and velocity std after the first 10 s."""
    from companion.estimation import EstimatorParams
    params = EstimatorParams(accel_std_m_s2=accel_std_m_s2)
    rng = np.random.default_rng(5)
    est, pos, vel = NavEstimate(), [], []
    for k in range(5000):          # 100 s at 50 Hz, fixes at 5 Hz
        t = k * 0.02
        gps = []
        if k % 10 == 0:
            vn, ve = rng.normal(0, 0.1, 2)
            gps = [_fix(t, rng.normal(0, 0.6), rng.normal(0, 0.6), math.hypot(vn, ve), math.degrees(math.atan2(ve, vn)))]
        est = update(est, t, gps, [AttitudeObservation(t, 0.0, 0.0, 0.0, 0.0)], params, origin=ORIGIN)
        if t > 10:
            pos.append(est.north_m)
            vel.append(est.x[2])
    return float(np.std(pos)), float(np.std(vel))


def test_a_lower_process_noise_keeps_more_of_the_gps_noise_out_of_a_held_boats_estimate():
    """The controller file's navigation.accel_std_m_s2 (the mu_asv's station file: 0.2 against the
    default 0.3): what the position loops see of the GPS noise when the boat holds still.  The
    velocity is the part that gains (the position is set by the fixes' weight, eph 0.3 m here)."""
    pos_03, vel_03 = _held_boat_estimate_std(0.3)
    pos_02, vel_02 = _held_boat_estimate_std(0.2)
    print(f"0.3: {pos_03:.3f} m, {vel_03:.3f} m/s; 0.2: {pos_02:.3f} m, {vel_02:.3f} m/s")
    assert vel_02 < 0.85 * vel_03               # measured 0.027 against 0.034 m/s
    assert pos_02 < 1.02 * pos_03               # the position no worse: 0.092 m both
    assert pos_03 < 0.15 and vel_03 < 0.05      # both well inside one 0.6 m fix, 0.1 m/s
