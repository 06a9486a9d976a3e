"""Irregular long-crested waves: spectrum, component synthesis, first-order and drift forces.

Spectra from REFERENCE.md section 4: JONSWAP (gamma 3.3) or modified Pierson-Moskowitz.
Elevation zeta = sum A_k cos(k_k x_w - omega_k t + eps_k), A_k = sqrt(2 S(omega_k) d_omega),
with x_w the position along the propagation direction: evaluating the phase at the moving
hull gives the encounter frequency omega - k U cos(beta) without a separate formula.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import special

from companion.frames import GRAVITY_M_S2, RHO_WATER_KG_M3


def default_peak_period_s(hs_m: float) -> float:
    """Fully developed sea: omega_p = 0.4 sqrt(g / Hs) (Pierson-Moskowitz), i.e. T_p ~ 5 sqrt(Hs)."""
    return 2.0 * math.pi / (0.4 * math.sqrt(GRAVITY_M_S2 / hs_m))


def jonswap_spectrum(omega: np.ndarray, hs_m: float, tp_s: float, gamma: float = 3.3) -> np.ndarray:
    """S(omega) in m^2 s (REFERENCE.md section 4)."""
    w0 = 2.0 * math.pi / tp_s
    sigma = np.where(omega <= w0, 0.07, 0.09)
    peak = gamma ** np.exp(-((omega - w0) ** 2) / (2.0 * sigma ** 2 * w0 ** 2))
    return ((1.0 - 0.287 * math.log(gamma)) * (5.0 / 16.0) * hs_m ** 2 * w0 ** 4 * omega ** -5.0
            * np.exp(-1.25 * (w0 / omega) ** 4) * peak)


def pierson_moskowitz_spectrum(omega: np.ndarray, hs_m: float, tp_s: float) -> np.ndarray:
    """Modified PM with peak period T0: A = 487 Hs^2 / T0^4, B = 1949 / T0^4."""
    a, b = 487.0 * hs_m ** 2 / tp_s ** 4, 1949.0 / tp_s ** 4
    return a * omega ** -5.0 * np.exp(-b * omega ** -4.0)


@dataclass(frozen=True)
class WaveComponents:
    amplitude_m: np.ndarray
    omega_rad_s: np.ndarray
    wavenumber_rad_m: np.ndarray
    phase_rad: np.ndarray
    propagation_rad: float  # NED bearing the waves travel towards

    @property
    def sum_amplitude_sq_m2(self) -> float:
        return float(np.sum(self.amplitude_m ** 2))


def synthesize(hs_m: float, tp_s: float, spectrum: str, n_components: int, propagation_rad: float,
               rng: np.random.Generator) -> WaveComponents:
    """Equal-energy synthesis: the spectrum over 0.3 .. 5 omega_p is cut into n bins of equal
    variance, each represented by one component at a random frequency inside it (drawn by the
    bin's energy distribution) with random phase.  Equal-energy bins resolve JONSWAP's narrow
    peak with few components; the random frequencies keep the record from repeating."""
    w0 = 2.0 * math.pi / tp_s
    grid = np.linspace(0.3 * w0, 5.0 * w0, 4000)
    spec = jonswap_spectrum(grid, hs_m, tp_s) if spectrum == "jonswap" else pierson_moskowitz_spectrum(grid, hs_m, tp_s)
    cumulative = np.concatenate(([0.0], np.cumsum(0.5 * (spec[1:] + spec[:-1]) * np.diff(grid))))
    m0 = cumulative[-1]
    levels = (np.arange(n_components) + rng.uniform(0.0, 1.0, n_components)) * (m0 / n_components)
    omega = np.interp(levels, cumulative, grid)
    phase = rng.uniform(0.0, 2.0 * math.pi, n_components)
    return WaveComponents(
        amplitude_m=np.full(n_components, math.sqrt(2.0 * m0 / n_components)),
        omega_rad_s=omega,
        wavenumber_rad_m=omega ** 2 / GRAVITY_M_S2,  # deep water dispersion
        phase_rad=phase,
        propagation_rad=propagation_rad,
    )


def reflection_sq(k_draft):
    """Share of a wave's energy a wall-sided hull of draft T reflects, R^2, at k T: Ursell's fixed
    vertical barrier in deep water (Proc. Cambridge Phil. Soc. 43, 1947: R = pi I1(kT) /
    sqrt(pi^2 I1(kT)^2 + K1(kT)^2)).  Long waves pass under a shallow hull (R ~ pi (kT)^2 / 2),
    short ones are sent back (R -> 1): the mean drift force 1/2 rho g R^2 A^2 is a short-wave
    force, about nothing for a 0.2 m draft in 20 m waves."""
    x = np.maximum(np.asarray(k_draft, float), 1e-9)
    pi_i1, k1 = math.pi * special.i1e(x), special.k1e(x) * np.exp(-2.0 * x)   # both scaled by e^-x
    return pi_i1 ** 2 / (pi_i1 ** 2 + k1 ** 2)


def drift_amplitude_sq_m2(c: WaveComponents, draft_m: float) -> float:
    """sum R_k^2 A_k^2 over the components: what drives the mean drift force on this draft."""
    return float(np.sum(reflection_sq(c.wavenumber_rad_m * draft_m) * c.amplitude_m ** 2))


def phase_at(t_s, north_m, east_m, comps_omega, comps_k, comps_phase, propagation_rad):
    """Phase of every component at the given positions; positions may be floats or (N,) arrays."""
    along = np.asarray(north_m * math.cos(propagation_rad) + east_m * math.sin(propagation_rad))
    return comps_k * along[..., None] - comps_omega * t_s + comps_phase


def elevation_m(t_s, north_m, east_m, c: WaveComponents):
    theta = phase_at(t_s, north_m, east_m, c.omega_rad_s, c.wavenumber_rad_m, c.phase_rad, c.propagation_rad)
    return np.sum(c.amplitude_m * np.cos(theta), axis=-1)


def wave_force_amplitudes(c: WaveComponents, draft_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Per-component amplitudes of the particle acceleration at half draft, omega^2 A e^(-k T/2),
    and of its gradient along the waves (times k); constant over a run, so computed once."""
    accel = c.omega_rad_s ** 2 * c.amplitude_m * np.exp(-0.5 * c.wavenumber_rad_m * draft_m)
    return accel, accel * c.wavenumber_rad_m


def _length_averaging(x):
    """Over a hull of length L, a component of along-hull wavenumber k_x has its pressure summed
    over the hull: with x = k_x L / 2 the lateral force scales by sin(x)/x and the yaw moment (its
    first moment, L^2/12 k_x for a long wave) by 3 (sin x - x cos x) / x^3.  Both are 1 for waves
    long against the hull and fall off for short ones, which push one part of the hull one way
    and the next the other way (a ripple of 1 cm and 0.5 m length, Tp 0.6 s, otherwise threw the
    otter's heading about by +-25 deg/s: its particle accelerations grow as omega^2)."""
    ax = np.abs(x)
    small = ax < 1e-3
    safe = np.where(small, 1.0, ax)
    force = np.where(small, 1.0 - ax * ax / 6.0, np.sin(safe) / safe)
    moment = np.where(small, 1.0 - ax * ax / 10.0, 3.0 * (np.sin(safe) - safe * np.cos(safe)) / safe ** 3)
    return force, moment


def wave_forces(t_s, north_m, east_m, heading_rad, accel_amp, slope_amp, omega, k, phase, propagation_rad,
                sum_a2, surge_mass_kg, sway_mass_kg, length_m, beam_m, drift_coefficient):
    """First-order and mean drift wave forces in body axes (X, Y in N, N in N m).

    First order: a hull short against the wave length feels the horizontal particle
    acceleration a = omega^2 A e^(-k T/2) sin(theta) times its mass plus added mass (Froude-
    Krylov + diffraction, the Morison inertia regime); the yaw moment is the first moment of
    the lateral force along the hull, (m - Y_vdot) a_y k cos(beta_r) L^2 / 12.  Waves not long
    against the hull are averaged over its length and beam (``_length_averaging``: the pressure
    summed over a rectangular waterplane).
    Mean drift: 1/2 rho g C sum R_k^2 A_k^2 on the projected length, along the propagation
    direction (``sum_a2`` = sum R_k^2 A_k^2 from ``drift_amplitude_sq_m2``; C, the hull's
    drift_coefficient, scales the wall's reflection to its shape); it grows with Hs^2.
    Arrays: amplitudes/omega/k/phase (K,) or (N, K); positions floats or (N,).
    """
    theta = phase_at(t_s, north_m, east_m, omega, k, phase, propagation_rad)
    beta_r = propagation_rad - heading_rad
    cb, sb = np.cos(beta_r), np.sin(beta_r)
    along, turning = _length_averaging(k * (0.5 * length_m) * np.asarray(cb)[..., None])
    across, _ = _length_averaging(k * (0.5 * beam_m) * np.asarray(sb)[..., None])
    accel = np.sum(accel_amp * along * across * np.sin(theta), axis=-1)
    slope_moment = np.sum(slope_amp * turning * across * np.cos(theta), axis=-1)
    drift = 0.5 * RHO_WATER_KG_M3 * GRAVITY_M_S2 * drift_coefficient * sum_a2 * (
        length_m * np.abs(sb) + beam_m * np.abs(cb))
    x = surge_mass_kg * accel * cb + drift * cb
    y = sway_mass_kg * accel * sb + drift * sb
    n = sway_mass_kg * slope_moment * sb * cb * length_m ** 2 / 12.0
    return x, y, n
