"""Wind, waves and current act the way their physics and coefficients say."""
import math

import numpy as np
import pytest

from companion.config.vehicle import load_vehicle
from companion.frames import EAST, HEADING, SURGE, SWAY, RHO_AIR_KG_M3
from sitl.environment import EnvironmentConfig, realize
from sitl.hull import hull_coefficients, wind_force
from sitl.vessel import Vessel
from sitl.waves import elevation_m, wave_force_amplitudes, wave_forces
from sitl.wind import air_velocity_ned

OTTER = load_vehicle("otter")


def _wind(heading_deg, from_deg, speed=10.0, u=0.0, v=0.0):
    wn, we = air_velocity_ned(speed, math.radians(from_deg))
    h = math.radians(heading_deg)
    return wind_force(u, v, math.cos(h), math.sin(h), wn, we, hull_coefficients(OTTER))


def test_head_wind_pushes_astern():
    x, y, n = _wind(0.0, 0.0)
    w = OTTER.windage
    assert x == pytest.approx(-0.5 * RHO_AIR_KG_M3 * 100.0 * w.c_x * w.frontal_area_m2)
    assert x < 0 and abs(y) < 1e-9 and abs(n) < 1e-9
    assert _wind(90.0, 90.0)[0] == pytest.approx(x)  # same relative to the bow, any heading


def test_wind_from_starboard_pushes_to_port():
    x, y, n = _wind(0.0, 90.0)
    w = OTTER.windage
    assert y == pytest.approx(-0.5 * RHO_AIR_KG_M3 * 100.0 * w.c_y * w.lateral_area_m2)
    assert abs(n) < 1e-6  # sin 2 gamma = 0 on the beam
    s = Vessel(OTTER, EnvironmentConfig(wind_speed_m_s=10.0, wind_from_deg=90.0))
    for _ in range(2000):
        s.step([1500.0, 1500.0])
    assert s.state[EAST] < -1.0 and s.state[SWAY] < 0.0  # drifted west = to port


def test_wind_on_the_starboard_bow_yaws_as_c_n_says():
    x, y, n = _wind(0.0, 45.0)
    w = OTTER.windage
    # gamma = -45 deg: C_N = c_n sin(2 gamma) = -c_n
    assert n == pytest.approx(-0.5 * RHO_AIR_KG_M3 * 100.0 * w.c_n * w.lateral_area_m2 * OTTER.hull.length_m)
    s = Vessel(OTTER, EnvironmentConfig(wind_speed_m_s=10.0, wind_from_deg=45.0))
    for _ in range(100):
        s.step([1500.0, 1500.0])
    assert s.state[HEADING] < 0.0


def test_relative_wind_includes_the_hull_speed():
    # running at 3 m/s into still air feels a 3 m/s head wind
    x_moving, _, _ = _wind(0.0, 0.0, speed=0.0, u=3.0)
    x_still, _, _ = _wind(0.0, 0.0, speed=3.0)
    assert x_moving == pytest.approx(x_still)


@pytest.mark.parametrize("seed", [1, 2, 3])
@pytest.mark.parametrize("spectrum", ["jonswap", "pierson_moskowitz"])
def test_wave_elevation_variance_is_hs_squared_over_16(seed, spectrum):
    hs = 1.2
    env = EnvironmentConfig(wave_hs_m=hs, wave_spectrum=spectrum)
    waves = realize(env, seed).waves
    t = np.arange(0.0, 3600.0, 0.25)
    zeta = np.array([elevation_m(tk, 0.0, 0.0, waves) for tk in t])
    assert np.var(zeta) == pytest.approx(hs ** 2 / 16.0, rel=0.10)


def test_default_peak_period_grows_with_hs():
    assert EnvironmentConfig(wave_hs_m=1.0).peak_period_s == pytest.approx(5.02, abs=0.01)
    assert EnvironmentConfig(wave_hs_m=0.25).peak_period_s == pytest.approx(2.51, abs=0.01)


def _mean_wave_force(hs, heading=0.0, waves_from=0.0, vehicle=OTTER, tp_s=3.0):
    env = EnvironmentConfig(wave_hs_m=hs, wave_from_deg=waves_from, wave_peak_period_s=tp_s)
    w = realize(env, 5).waves
    amps = wave_force_amplitudes(w, vehicle.hull.draft_m)
    t = np.arange(0.0, 1200.0, 0.1)
    forces = np.array([wave_forces(tk, 0.0, 0.0, math.radians(heading), *amps, w.omega_rad_s, w.wavenumber_rad_m,
                                   w.phase_rad, w.propagation_rad, w.sum_amplitude_sq_m2,
                                   surge_mass_kg=100.0, sway_mass_kg=200.0, length_m=2.0, beam_m=1.0,
                                   drift_coefficient=0.2) for tk in t])
    return forces.mean(axis=0), forces.std(axis=0)


def test_mean_drift_force_grows_with_hs_squared_and_pushes_downwave():
    (x1, y1, _), (sx1, _, _) = _mean_wave_force(0.5)
    (x2, _, _), _ = _mean_wave_force(1.0)
    assert x1 < 0.0 and x2 < 0.0  # head seas push astern
    assert abs(y1) < 1e-6
    assert x2 / x1 == pytest.approx(4.0, rel=0.02)
    assert sx1 > 2 * abs(x1)  # the first-order force oscillates more than its mean


def test_beam_seas_push_sideways():
    (x, y, _), _ = _mean_wave_force(1.0, waves_from=-90.0)  # from port
    assert y > 0.0 and abs(x) < 1e-6 * abs(y)


def test_current_carries_a_drifting_hull_at_its_speed():
    env = EnvironmentConfig(current_speed_m_s=0.5, current_to_deg=90.0)
    s = Vessel(OTTER, env)
    for _ in range(6000):
        s.step([1500.0, 1500.0])
    x = s.state
    assert x[SWAY] == pytest.approx(0.5, rel=0.01)  # heading north, the current sets east = starboard
    assert abs(x[SURGE]) < 1e-6


def test_gusts_have_the_configured_standard_deviation():
    from sitl.wind import gust_m_s
    env = EnvironmentConfig(wind_speed_m_s=8.0, gust_std_m_s=1.5, gust_time_constant_s=10.0)
    g = realize(env, 11).gusts
    t = np.arange(0.0, 20000.0, 0.5)
    series = np.array([gust_m_s(tk, g.amplitude_m_s, g.omega_rad_s, g.phase_rad) for tk in t])
    assert np.std(series) == pytest.approx(1.5, rel=0.10)
    assert abs(np.mean(series)) < 0.15


def test_length_averaging_is_one_for_long_waves_and_falls_for_short():
    from sitl.waves import _length_averaging
    force, moment = _length_averaging(np.array([0.0, 1e-4, 0.5, math.pi, 10.0]))
    assert force[:2] == pytest.approx([1.0, 1.0], abs=1e-8) and moment[:2] == pytest.approx([1.0, 1.0], abs=1e-8)
    assert force[2] == pytest.approx(math.sin(0.5) / 0.5, rel=1e-12)
    assert moment[2] == pytest.approx(3 * (math.sin(0.5) - 0.5 * math.cos(0.5)) / 0.5 ** 3, rel=1e-12)
    assert abs(force[3]) < 1e-12              # a whole wave length on the hull: no net force
    assert abs(force[4]) < 0.06 and abs(moment[4]) < 0.04


def test_a_ripple_hardly_moves_the_hull_while_long_waves_do():
    """Hs 1.3 cm at the default Tp (0.57 s, 0.5 m long): the unaveraged first moment threw the
    otter's heading about by +-25 deg/s; summed over the 2 m hull it is a few per cent of that."""
    hs = 0.013
    _, (sx, sy, sn) = _mean_wave_force(hs, waves_from=45.0, tp_s=5.0 * math.sqrt(hs))
    # the same ripple without the averaging: the hull taken as a point (length and beam ~0)
    env = EnvironmentConfig(wave_hs_m=hs, wave_from_deg=45.0, wave_peak_period_s=5.0 * math.sqrt(hs))
    w = realize(env, 5).waves
    amps = wave_force_amplitudes(w, OTTER.hull.draft_m)
    t = np.arange(0.0, 300.0, 0.1)
    point = np.array([wave_forces(tk, 0.0, 0.0, 0.0, *amps, w.omega_rad_s, w.wavenumber_rad_m, w.phase_rad,
                                  w.propagation_rad, w.sum_amplitude_sq_m2, surge_mass_kg=100.0, sway_mass_kg=200.0,
                                  length_m=1e-6, beam_m=1e-6, drift_coefficient=0.2) for tk in t])
    assert sy < 0.15 * point[:, 1].std()
    # long waves (Tp 8 s, 100 m) on the same hull: as before, within 1 %
    (_, _, _), (lx, ly, ln) = _mean_wave_force(0.5, waves_from=45.0, tp_s=8.0)
    amps8 = EnvironmentConfig(wave_hs_m=0.5, wave_from_deg=45.0, wave_peak_period_s=8.0)
    w8 = realize(amps8, 5).waves
    a8 = wave_force_amplitudes(w8, OTTER.hull.draft_m)
    t8 = np.arange(0.0, 1200.0, 0.1)
    raw_y = np.array([np.sum(200.0 * a8[0] * np.sin(w8.wavenumber_rad_m * 0.0 - w8.omega_rad_s * tk + w8.phase_rad))
                      * math.sin(w8.propagation_rad) for tk in t8])
    assert ly == pytest.approx(raw_y.std(), rel=0.01)


def test_mean_drift_is_a_short_wave_force():
    """Ursell's barrier: R^2 ~ (pi/2 (kT)^2)^2 for long waves, -> 1 for short ones; a 0.2 m draft
    in a Tp 3.5 s sea (20 m waves) is pushed by well under 1 % of what a wall would be."""
    from sitl.waves import drift_amplitude_sq_m2, reflection_sq
    r = reflection_sq(np.array([0.01, 0.066, 1.0, 5.0]))
    assert r[0] == pytest.approx((math.pi / 2 * 0.01 ** 2) ** 2, rel=1e-3)
    assert r[1] < 1e-4 and 0.85 < r[2] < 0.95 and r[3] > 0.9999
    long_sea = realize(EnvironmentConfig(wave_hs_m=0.5, wave_peak_period_s=3.5), 5).waves
    assert drift_amplitude_sq_m2(long_sea, 0.2) < 0.01 * long_sea.sum_amplitude_sq_m2
    short_sea = realize(EnvironmentConfig(wave_hs_m=0.05, wave_peak_period_s=0.6), 5).waves
    assert drift_amplitude_sq_m2(short_sea, 0.2) > 0.5 * short_sea.sum_amplitude_sq_m2
