"""Step-response and hold metrics, as the report and the evaluation define them.

steady error  |mean(y over the last 25 % of the step) - target| / |step size| x 100
settling time first time after which y stays within the band (default 2 % of the step
              size, or an absolute band) until the step ends, measured from the step start
overshoot     max excursion beyond the target in the step's direction / |step size| x 100
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class StepMetrics:
    steady_error_pct: float
    settling_time_s: float
    overshoot_pct: float
    steady_value: float


def step_metrics(t: np.ndarray, y: np.ndarray, initial: float, target: float, band_pct: float = 2.0,
                 band_abs: float | None = None, tail_share: float = 0.25) -> StepMetrics:
    t, y = np.asarray(t, float), np.asarray(y, float)
    size = target - initial
    scale = abs(size) if abs(size) > 1e-12 else 1.0
    tail = t >= t[0] + (1.0 - tail_share) * (t[-1] - t[0])
    steady = float(np.mean(y[tail]))
    band = band_abs if band_abs is not None else band_pct / 100.0 * scale
    outside = np.where(np.abs(y - target) > band)[0]
    if len(outside) == 0:
        settling = 0.0
    elif outside[-1] == len(y) - 1:
        settling = float("inf")
    else:
        settling = float(t[outside[-1] + 1] - t[0])
    direction = 1.0 if size >= 0 else -1.0
    overshoot = max(0.0, float(np.max(direction * (y - target)))) / scale * 100.0
    return StepMetrics(abs(steady - target) / scale * 100.0, settling, overshoot, steady)


def hold_metrics(north: np.ndarray, east: np.ndarray, heading_err_rad: np.ndarray, point=(0.0, 0.0)) -> dict:
    d = np.hypot(np.asarray(north) - point[0], np.asarray(east) - point[1])
    h = np.degrees(np.abs(np.asarray(heading_err_rad)))
    return {"p95_distance_m": float(np.percentile(d, 95)), "max_distance_m": float(np.max(d)),
            "p95_heading_err_deg": float(np.percentile(h, 95)), "share_within_1m": float(np.mean(d <= 1.0)),
            "share_within_5deg": float(np.mean(h <= 5.0))}
