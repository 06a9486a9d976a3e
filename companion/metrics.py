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


@dataclass(frozen=True)
class SlidingCheck:
    share_held: float         # of the time outside the boundary layer, where S dS/dt <= -eta |S| held
    reaching_time_s: float    # first time |S| <= phi (inf: never)
    reaching_bound_s: float   # |S(0)| / eta, the sliding condition's bound on the time to reach S = 0
    time_outside_s: float


def sliding_condition(t: np.ndarray, s: np.ndarray, eta: float, phi: float, tolerance: float = 0.02) -> SlidingCheck:
    """Seed 000 eqs. (10)/(22): S S_dot <= -eta |S| while |S| > phi.  The law makes it an
    equality where the model is exact, so a numerical dS/dt (central differences) is allowed
    ``tolerance`` of eta before it counts as violated."""
    t, s = np.asarray(t, float), np.asarray(s, float)
    ds = np.gradient(s, t)
    outside = np.abs(s) > phi
    held = s * ds <= -(1.0 - tolerance) * eta * np.abs(s)
    dt = np.gradient(t)
    time_out = float(np.sum(dt[outside]))
    share = float(np.sum(dt[outside & held]) / time_out) if time_out > 0 else 1.0
    inside = np.where(~outside)[0]
    reach = float(t[inside[0]] - t[0]) if len(inside) else float("inf")
    return SlidingCheck(share, reach, abs(float(s[0])) / eta if eta > 0 else float("inf"), time_out)
