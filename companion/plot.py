"""``companion plot LOG``: response and track PNGs from a companion.csv."""
from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np


def read_log(path: Path) -> dict[str, np.ndarray]:
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    cols: dict[str, np.ndarray] = {}
    for key in (rows[0].keys() if rows else []):
        vals = []
        for r in rows:
            try:
                vals.append(float(r[key]) if r[key] != "" else math.nan)
            except ValueError:
                vals.append(r[key])
        cols[key] = np.array(vals, dtype=object if any(isinstance(v, str) for v in vals) else float)
    return cols


def plot_log(log: Path, out_dir: Path | None = None) -> list[Path]:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    if log.is_dir():
        log = log / "companion.csv"
    out_dir = out_dir or log.parent
    out_dir.mkdir(parents=True, exist_ok=True)
    c = read_log(log)
    t = c["t_s"] - c["t_s"][0]
    fig, ax = plt.subplots(4, 1, figsize=(10, 11), sharex=True)
    ax[0].plot(t, c["surge_m_s"], label="surge (estimate)")
    ax[0].plot(t, c["sp_surge_m_s"], "--", label="set-point")
    ax[0].set_ylabel("m/s")
    ax[1].plot(t, np.degrees(c["heading_rad"]), label="heading")
    ax[1].plot(t, np.degrees(c["sp_heading_rad"].astype(float)), "--", label="set-point")
    ax[1].set_ylabel("deg")
    if "sp_hold_north_m" in c and np.isfinite(c["sp_hold_north_m"].astype(float)).any():
        d = np.hypot(c["north_m"] - c["sp_hold_north_m"].astype(float), c["east_m"] - c["sp_hold_east_m"].astype(float))
        ax[2].plot(t, d, label="distance from hold point")
        ax[2].set_ylabel("m")
    else:
        ax[2].plot(t, np.degrees(c["roll_rate_rad_s"]), label="roll rate")
        ax[2].set_ylabel("deg/s")
    for key in c:
        if key.startswith("pwm_"):
            ax[3].plot(t, c[key], label=key[4:])
    ax[3].set_ylabel("PWM us")
    ax[3].set_xlabel("time s")
    for a in ax:
        a.grid(True)
        a.legend(loc="best", fontsize=8)
    fig.tight_layout()
    p1 = out_dir / "response.png"
    fig.savefig(p1, dpi=90)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(7, 7))
    ax.plot(c["east_m"], c["north_m"], label="track")
    if "sp_hold_north_m" in c:
        ax.plot(c["sp_hold_east_m"].astype(float), c["sp_hold_north_m"].astype(float), "r+", markersize=14,
                label="hold point")
    ax.set_xlabel("east m")
    ax.set_ylabel("north m")
    ax.axis("equal")
    ax.grid(True)
    ax.legend()
    p2 = out_dir / "track.png"
    fig.savefig(p2, dpi=90)
    plt.close(fig)
    return [p1, p2]
