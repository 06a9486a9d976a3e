"""``companion plot LOG``: response and track PNGs from a companion.csv."""
from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np


class EmptyLogError(ValueError):
    """The log has its header but no complete row yet."""


def read_log(path: Path) -> dict[str, np.ndarray]:
    """Columns of a companion.csv.  A last row cut short (the process killed mid-write, a power
    cut) is left out rather than failing the whole log."""
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        rows = [r for r in reader if None not in r.values() and None not in r]
        names = reader.fieldnames or []
    cols: dict[str, np.ndarray] = {}
    if not rows:
        return {k: np.zeros(0) for k in names}
    for key in rows[0].keys():
        vals = []
        for r in rows:
            try:
                vals.append(float(r[key]) if r[key] != "" else math.nan)
            except ValueError:
                vals.append(r[key])
        cols[key] = np.array(vals, dtype=object if any(isinstance(v, str) for v in vals) else float)
    return cols


def held_heading_rad(c: dict[str, np.ndarray]) -> np.ndarray:
    """The heading the companion held each tick: its loops' set-point (``heading_sp``, which a
    station keeper's weathervane turns away from the mission's heading), the mission's
    ``sp_heading_rad`` where the log has no such column or value."""
    mission = c["sp_heading_rad"].astype(float)
    if "heading_sp" not in c:
        return mission
    held = c["heading_sp"].astype(float)
    return np.where(np.isfinite(held), held, mission)


LINE_STYLES = ("-", "--", ":", "-.")
FAULT_STATES = ("neutral", "released")


def _spans(t: np.ndarray, mask: np.ndarray) -> list[tuple[float, float]]:
    """(start, end) times of the runs of True in ``mask``."""
    out, start = [], None
    for ti, m in zip(t, mask):
        if m and start is None:
            start = ti
        elif not m and start is not None:
            out.append((start, ti))
            start = None
    if start is not None:
        out.append((start, t[-1]))
    return out


def _step_starts(t: np.ndarray, steps: np.ndarray) -> list[tuple[float, str]]:
    out, prev = [], None
    for ti, name in zip(t, steps):
        name = "" if not isinstance(name, str) else name
        if name != prev and name:
            out.append((ti, name))
        prev = name
    return out


def sea_from_sitl_args(args: list[str]) -> str:
    """``["--wind", "10,0", "--waves", "0.3"]`` -> "wind 10 m/s from 0 deg, waves Hs 0.3 m"."""
    words = {"--wind": ("wind", ("{} m/s", "from {} deg")), "--waves": ("waves", ("Hs {} m", "Tp {} s", "from {} deg")),
             "--current": ("current", ("{} m/s", "to {} deg")), "--gust": ("gusts", ("std {} m/s", "T {} s"))}
    out = []
    for flag, value in zip(args[::2], args[1::2]):
        if flag in words:
            name, forms = words[flag]
            out.append(" ".join([name] + [f.format(v) for v, f in zip(value.split(","), forms)]))
    return ", ".join(out) or "calm water"


def run_title(log: Path, title: str | None = None) -> str:
    """The plots' title: given, else from the run's ``run.json`` (vehicle, controller, mission,
    sea), else the run folder's name."""
    if title:
        return title
    info_path = log.parent / "run.json"
    if info_path.is_file():
        import json
        try:
            info = json.loads(info_path.read_text())
        except ValueError:
            info = {}
        parts = [info.get(k) for k in ("vehicle", "controller", "mission") if info.get(k)]
        parts.append(f"sea: {info['sea']}" if info.get("sea") else "sea: not recorded")
        if info.get("started_utc"):
            parts.append(info["started_utc"])
        return ", ".join(parts)
    return log.parent.name


def plot_log(log: Path, out_dir: Path | None = None, title: str | None = None) -> list[Path]:
    """response.png and track.png: title naming vehicle and sea, step boundaries (dotted
    lines) and faults (shaded: outputs neutral or released) marked, each actuator in its own
    line style, the track's start and end marked."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    if log.is_dir():
        log = log / "companion.csv"
    out_dir = out_dir or log.parent
    out_dir.mkdir(parents=True, exist_ok=True)
    c = read_log(log)
    if len(c.get("t_s", ())) == 0:
        raise EmptyLogError(f"{log} has no complete row yet: nothing to plot")
    title = run_title(log, title)
    t = c["t_s"] - c["t_s"][0]
    steps = _step_starts(t, c["step"]) if "step" in c else []
    faults = _spans(t, np.isin(c["safety"].astype(str), FAULT_STATES)) if "safety" in c else []
    fig, ax = plt.subplots(4, 1, figsize=(10, 11), sharex=True)
    fig.suptitle(title, fontsize=10)
    ax[0].plot(t, c["surge_m_s"], label="surge (estimate)")
    ax[0].plot(t, c["sp_surge_m_s"].astype(float), "--", label="set-point")
    ax[0].set_ylabel("m/s")
    ax[1].plot(t, np.degrees(c["heading_rad"]), label="heading")
    ax[1].plot(t, np.degrees(held_heading_rad(c)), "--", label="set-point (as held)")
    ax[1].set_ylabel("deg")
    if "sp_hold_north_m" in c and np.isfinite(c["sp_hold_north_m"].astype(float)).any():
        d = np.hypot(c["north_m"] - c["sp_hold_north_m"].astype(float), c["east_m"] - c["sp_hold_east_m"].astype(float))
        ax[2].plot(t, d, label="distance from hold point")
        ax[2].set_ylabel("m")
    else:
        ax[2].plot(t, np.degrees(c["roll_rate_rad_s"]), label="roll rate")
        ax[2].set_ylabel("deg/s")
    pwm_keys = [k for k in c if k.startswith("pwm_")]
    for i, key in enumerate(pwm_keys):  # overlapping actuators (port and starboard mains) stay visible
        ax[3].plot(t, c[key].astype(float), LINE_STYLES[i % len(LINE_STYLES)], linewidth=2.0 - 0.4 * (i % 3),
                   label=key[4:])
    ax[3].set_ylabel("PWM us")
    ax[3].set_xlabel("time s")
    for a in ax:
        for k, (ts, name) in enumerate(steps):
            a.axvline(ts, color="0.4", linestyle=":", linewidth=0.8)
            if a is ax[0]:
                a.annotate(name, (ts, 1.0), xycoords=("data", "axes fraction"), fontsize=7, rotation=0,
                           va="bottom", ha="left", xytext=(2, 2 + 8 * (k % 2)), textcoords="offset points")
        for j, (t0, t1) in enumerate(faults):
            a.axvspan(t0, t1, color="tab:red", alpha=0.15, linewidth=0, label="fault: neutral/released" if j == 0 else None)
        a.grid(True)
        a.legend(loc="best", fontsize=8)
    fig.tight_layout(rect=(0, 0, 1, 0.97))
    p1 = out_dir / "response.png"
    fig.savefig(p1, dpi=90)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(7, 7))
    fig.suptitle(title, fontsize=9)
    ax.plot(c["east_m"], c["north_m"], label="track")
    ok = np.isfinite(c["east_m"].astype(float)) & np.isfinite(c["north_m"].astype(float))
    if ok.any():
        e, n = c["east_m"].astype(float)[ok], c["north_m"].astype(float)[ok]
        ax.plot(e[0], n[0], "go", markersize=9, label="start")
        ax.plot(e[-1], n[-1], "ks", markersize=7, label="end")
    if "sp_hold_north_m" in c:
        ax.plot(c["sp_hold_east_m"].astype(float), c["sp_hold_north_m"].astype(float), "r+", markersize=14,
                label="hold point")
    if faults and "safety" in c:
        fm = np.isin(c["safety"].astype(str), FAULT_STATES) & ok
        if fm.any():
            ax.plot(c["east_m"].astype(float)[fm], c["north_m"].astype(float)[fm], ".", color="tab:red",
                    markersize=3, label="fault: neutral/released")
    ax.set_xlabel("east m")
    ax.set_ylabel("north m")
    ax.axis("equal")
    ax.grid(True)
    ax.legend()
    p2 = out_dir / "track.png"
    fig.savefig(p2, dpi=90)
    plt.close(fig)
    return [p1, p2]
