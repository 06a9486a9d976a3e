"""The sea state a simulation runs in: wind, gusts, waves and current, from one seed."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from companion.config.schema import choice, integer, number
from sitl.waves import WaveComponents, default_peak_period_s, synthesize
from sitl.wind import GustComponents, synthesize_gusts


@dataclass(frozen=True)
class EnvironmentConfig:
    wind_speed_m_s: float = number(0.0, 60.0, default=0.0)
    wind_from_deg: float = number(-360.0, 360.0, default=0.0)
    gust_std_m_s: float = number(0.0, 20.0, default=0.0)
    gust_time_constant_s: float = number(0.1, 600.0, default=20.0)
    gust_components: int = integer(1, 200, default=12)
    wave_hs_m: float = number(0.0, 15.0, default=0.0)
    wave_peak_period_s: float | None = number(0.5, 30.0, default=None, doc="default: 5 sqrt(Hs) (PM)")
    wave_from_deg: float | None = number(-360.0, 360.0, default=None, doc="default: the wind's direction")
    wave_spectrum: str = choice(("jonswap", "pierson_moskowitz"), default="jonswap")
    wave_components: int = integer(1, 500, default=20)
    current_speed_m_s: float = number(0.0, 10.0, default=0.0)
    current_to_deg: float = number(-360.0, 360.0, default=0.0)

    @property
    def peak_period_s(self) -> float:
        if self.wave_peak_period_s is not None:
            return self.wave_peak_period_s
        return default_peak_period_s(self.wave_hs_m)

    def current_ned_m_s(self) -> tuple[float, float]:
        to = math.radians(self.current_to_deg)
        return self.current_speed_m_s * math.cos(to), self.current_speed_m_s * math.sin(to)


@dataclass(frozen=True)
class EnvironmentRealization:
    """The random draws of one run: same config and seed give the same sea."""
    config: EnvironmentConfig
    waves: WaveComponents | None
    gusts: GustComponents | None


def realize(config: EnvironmentConfig, seed: int) -> EnvironmentRealization:
    rng = np.random.default_rng(seed)
    waves = gusts = None
    if config.wave_hs_m > 0.0:
        wave_from = config.wave_from_deg if config.wave_from_deg is not None else config.wind_from_deg
        waves = synthesize(config.wave_hs_m, config.peak_period_s, config.wave_spectrum,
                           config.wave_components, math.radians(wave_from) + math.pi, rng)
    if config.gust_std_m_s > 0.0:
        gusts = synthesize_gusts(config.gust_std_m_s, config.gust_time_constant_s, config.gust_components, rng)
    return EnvironmentRealization(config, waves, gusts)
