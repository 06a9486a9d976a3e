"""Wind: mean speed and direction, plus gusts.

Gusts are a first-order Gauss-Markov process (REFERENCE.md section 4), realised as a sum of
cosines whose amplitudes follow its one-sided spectrum S(w) = (2 sigma^2 T / pi) / (1 + (w T)^2).
All randomness is drawn at reset, so stepping is deterministic and vectorises over vehicles.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class GustComponents:
    amplitude_m_s: np.ndarray
    omega_rad_s: np.ndarray
    phase_rad: np.ndarray


def gust_spectrum(omega: np.ndarray, std_m_s: float, time_constant_s: float) -> np.ndarray:
    return (2.0 * std_m_s ** 2 * time_constant_s / math.pi) / (1.0 + (omega * time_constant_s) ** 2)


def synthesize_gusts(std_m_s: float, time_constant_s: float, n_components: int,
                     rng: np.random.Generator) -> GustComponents:
    """Log-spaced bins from 0.01/T to 30/T; amplitudes rescaled so their variance is sigma^2
    exactly (the bins miss a little of the spectrum's tails)."""
    edges = np.geomspace(0.01 / time_constant_s, 30.0 / time_constant_s, n_components + 1)
    omega = np.sqrt(edges[:-1] * edges[1:]) * np.exp(rng.uniform(-0.5, 0.5, n_components) * np.log(edges[1] / edges[0]))
    amp = np.sqrt(2.0 * gust_spectrum(omega, std_m_s, time_constant_s) * np.diff(edges))
    amp *= std_m_s / math.sqrt(0.5 * float(np.sum(amp ** 2)))
    return GustComponents(amp, omega, rng.uniform(0.0, 2.0 * math.pi, n_components))


def gust_m_s(t_s: float, amp, omega, phase):
    return np.sum(amp * np.cos(omega * t_s + phase), axis=-1)


def air_velocity_ned(speed_m_s, from_rad: float):
    """NED velocity of the air (it blows towards from + pi)."""
    return -speed_m_s * math.cos(from_rad), -speed_m_s * math.sin(from_rad)
