"""``companion demo`` (what ``scripts/demo`` runs): the bundled SITL as its own process, the
companion over UDP, a built-in mission (speed step, heading steps, station keeping in wind
and waves), then a report table and PNGs of the responses and the track."""
from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np

from companion.config.controller import load_controller
from companion.config.loading import load_vehicle_any
from companion.config.mission import parse_mission
from companion.metrics import hold_metrics, step_metrics
from companion.plot import held_heading_rad, plot_log, read_log, sea_from_sitl_args
from companion.runtime.app import Companion
from companion.runtime.clock import VehicleClock
from companion.runtime.link import AutopilotLink
from smc_tools.sitl_process import start_sitl  # noqa: F401 (bench and tests use it from here too)

WIND_FROM_DEG = 0.0
DEMOS = {
    "mu_asv": {
        "controller": "mu_asv_station",
        "sitl_args": ["--wind", f"5,{WIND_FROM_DEG:g}", "--waves", "0.2"],
        "steps": [
            {"name": "speed step", "duration_s": 60, "surge_m_s": 1.0, "heading_deg": 0},
            {"name": "heading +30", "duration_s": 30, "surge_m_s": 1.0, "heading_deg": 30},
            {"name": "heading 0", "duration_s": 30, "surge_m_s": 1.0, "heading_deg": 0},
            {"name": "station keeping", "duration_s": 150, "hold": "here", "heading_deg": WIND_FROM_DEG},
        ],
    },
    "otter": {
        "controller": "otter_surge_heading",
        "sitl_args": ["--wind", f"5,{WIND_FROM_DEG:g}", "--waves", "0.2"],
        "steps": [
            {"name": "speed step", "duration_s": 60, "surge_m_s": 1.0, "heading_deg": 0},
            {"name": "heading +30", "duration_s": 40, "surge_m_s": 1.0, "heading_deg": 30},
            {"name": "heading 0", "duration_s": 40, "surge_m_s": 1.0, "heading_deg": 0},
        ],
    },
    "touristant": {
        "controller": "touristant_surge_heading",
        "sitl_args": ["--wind", f"5,{WIND_FROM_DEG:g}", "--waves", "0.2"],
        "steps": [
            {"name": "speed step", "duration_s": 60, "surge_m_s": 2.0, "heading_deg": 0},
            {"name": "heading +30", "duration_s": 40, "surge_m_s": 2.0, "heading_deg": 30},
            {"name": "heading 0", "duration_s": 40, "surge_m_s": 2.0, "heading_deg": 0},
        ],
    },
}

FIRST_TURN_DEG = 5.0   # the first step is judged as a heading step only when it turns at least this much

# Targets of issue 10 (the demo's sea: at least 5 m/s wind and 0.2 m waves).  Speed and heading
# are judged on their mean over WAVE_MEAN_S (longer than the waves' peak period, 2.2 s at
# Hs 0.2 m): no controller on this boat can, or should, cancel first-order wave motion.
WAVE_MEAN_S = 3.0
HOLD_SETTLE_S = 60.0   # the boat arrives at 1 m/s and its 13.6 s drive needs ~10 m to stop
TARGETS = {
    "surge m/s": {"overshoot_pct": 10.0, "settling_time_s": 30.0, "steady_error_pct": 2.0},
    "heading deg": {"overshoot_pct": 10.0, "settling_time_s": 20.0, "steady_error_deg": 1.0},
    "hold": {"p95_distance_m": 0.5, "p95_heading_err_deg": 3.0, "mains_pwm_std_us": 60.0},
}


def moving_mean(t: np.ndarray, y: np.ndarray, window_s: float) -> np.ndarray:
    """Centred moving mean over ``window_s``; near the ends, the mean of the samples there are."""
    y = np.asarray(y, float)
    if len(t) < 3:
        return y
    half = max(1, int(round(window_s / float(np.median(np.diff(t))) / 2)))
    c = np.concatenate(([0.0], np.cumsum(y)))
    i = np.arange(len(y))
    lo, hi = np.maximum(0, i - half), np.minimum(len(y), i + half + 1)
    return (c[hi] - c[lo]) / (hi - lo)


def _finite(v: float, digits: int) -> float | None:
    return round(v, digits) if math.isfinite(v) else None


def _judge(row: dict) -> dict:
    """Adds each target and pass/fail; a metric that is None (never settled) fails."""
    targets = TARGETS[row["quantity"]]
    row["targets"] = targets
    row["passed"] = all(row.get(k) is not None and row[k] <= limit for k, limit in targets.items())
    return row


def _mains(c: dict, sel: np.ndarray, names: list[str]) -> np.ndarray:
    cols = [f"pwm_{n}" for n in names if n.startswith("main") and f"pwm_{n}" in c]
    return np.column_stack([c[k][sel] for k in cols]) if cols else np.zeros((int(sel.sum()), 0))


def report(log_csv: Path, steps: list[dict], actuator_names: list[str] = ()) -> list[dict]:
    c = read_log(log_csv)
    t, names = c["t_s"], c["step"]
    rows = []
    prev_speed, prev_heading = 0.0, None
    for s in steps:
        sel = names == s["name"]
        if not sel.any():
            continue
        ts = t[sel]
        if "hold" in s:
            hn, he = c["sp_hold_north_m"][sel].astype(float), c["sp_hold_east_m"][sel].astype(float)
            settle = ts >= ts[0] + HOLD_SETTLE_S
            # against the heading the companion holds (its weathervane turns it off the mission's)
            herr = (c["heading_rad"][sel] - held_heading_rad(c)[sel] + math.pi) % (2 * math.pi) - math.pi
            hm = hold_metrics(c["north_m"][sel][settle] - hn[settle], c["east_m"][sel][settle] - he[settle], herr[settle])
            mains = _mains(c, sel, actuator_names)[settle]
            std = float(np.max(np.std(mains, axis=0))) if mains.size else 0.0
            rows.append(_judge({"step": s["name"], "quantity": "hold", **{k: round(v, 3) for k, v in hm.items()},
                                "mains_pwm_std_us": round(std, 1)}))
            continue
        if s.get("surge_m_s") is not None and s["surge_m_s"] != prev_speed:
            u = moving_mean(ts, c["surge_m_s"][sel], WAVE_MEAN_S)
            m = step_metrics(ts, u, prev_speed, s["surge_m_s"], band_pct=5.0)
            rows.append(_judge({"step": s["name"], "quantity": "surge m/s", "target": s["surge_m_s"],
                                "steady_error_pct": _finite(m.steady_error_pct, 2),
                                "settling_time_s": _finite(m.settling_time_s, 1),
                                "overshoot_pct": _finite(m.overshoot_pct, 1)}))
            prev_speed = s["surge_m_s"]
        if isinstance(s.get("heading_deg"), (int, float)):
            h = moving_mean(ts, np.degrees(np.unwrap(c["heading_rad"][sel])), WAVE_MEAN_S)
            start = prev_heading if prev_heading is not None else h[0]
            # a step is a set-point change; on the first step only a real turn from where the boat
            # lies (a start a degree or two off the set-point made a row of overshoot 300 %)
            if abs(s["heading_deg"] - start) > (1.0 if prev_heading is not None else FIRST_TURN_DEG):
                m = step_metrics(ts, h, start, s["heading_deg"], band_abs=2.0)
                rows.append(_judge({"step": s["name"], "quantity": "heading deg", "target": s["heading_deg"],
                                    "steady_error_deg": _finite(m.steady_error_pct * abs(s["heading_deg"] - start)
                                                                / 100.0, 2),
                                    "settling_time_s": _finite(m.settling_time_s, 1),
                                    "overshoot_pct": _finite(m.overshoot_pct, 1)}))
            prev_heading = s["heading_deg"]
    return rows


def _cell(value, unit: str = "") -> str:
    return "never" if value is None else f"{value:g}{unit}"


def print_table(rows: list[dict]) -> None:
    print(f"steady error: mean of the last 25 % of a step; settling: stays within 5 % (speed) or 2 deg (heading); "
          f"speed and heading as {WAVE_MEAN_S:g} s means (waves); hold: after {HOLD_SETTLE_S:g} s")
    print(f"{'step':<17}{'quantity':<13}{'measured (target)':<74}{'result'}")
    for r in rows:
        tg = r["targets"]
        if r["quantity"] == "hold":
            cells = (f"p95 {r['p95_distance_m']:.2f} m (<= {tg['p95_distance_m']:g}), "
                     f"p95 heading {r['p95_heading_err_deg']:.2f} deg (<= {tg['p95_heading_err_deg']:g}), "
                     f"mains std {r['mains_pwm_std_us']:.0f} us (<= {tg['mains_pwm_std_us']:g})")
        else:
            steady = ("steady_error_pct", " %") if "steady_error_pct" in tg else ("steady_error_deg", " deg")
            cells = (f"steady {_cell(r[steady[0]], steady[1])} (<= {tg[steady[0]]:g}), "
                     f"settle {_cell(r['settling_time_s'], ' s')} (<= {tg['settling_time_s']:g}), "
                     f"overshoot {_cell(r['overshoot_pct'], ' %')} (<= {tg['overshoot_pct']:g})")
        # at least two spaces before the verdict, however long the measured cell
        print(f"{r['step']:<17}{r['quantity']:<13}{cells:<72}  {'pass' if r['passed'] else 'FAIL'}")


def run_demo(args) -> int:
    spec = DEMOS.get(args.vehicle)
    if spec is None:
        print(f"companion demo: no built-in mission for {args.vehicle}; choose {', '.join(DEMOS)}", file=sys.stderr)
        return 2
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    vehicle = load_vehicle_any(args.vehicle)
    controller = load_controller(spec["controller"])
    # the overrun watchdog guards a stalled loop; against a SITL at N x its periods are 1/N of
    # the wall time, so keep the boat's wall-clock budget (3 periods = 60 ms at 50 Hz)
    overrun_periods = min(100.0, controller.safety.overrun_periods * max(1.0, args.speedup))
    clock = VehicleClock(args.speedup)
    mission = parse_mission({"name": f"demo {args.vehicle}", "steps": spec["steps"]}, "<built-in demo mission>")
    t0 = clock.wall()
    sitl, port = start_sitl(args.vehicle, args.speedup, spec["sitl_args"])
    link = AutopilotLink(f"udpout:127.0.0.1:{port}", clock, tlog=out / "companion.tlog")
    try:
        app = Companion(link, clock, vehicle, controller, mission, log_dir=out, arm=True,
                        overrun_periods=overrun_periods, set_override_timeout=True)
        app.connect()
        stats = app.run()
        app.disarm()
    finally:
        link.close()
        sitl.terminate()
        sitl.wait(10)
    rows = report(out / "companion.csv", spec["steps"], [a.name for a in vehicle.actuators])
    pngs = plot_log(out / "companion.csv", out, title=f"companion demo: {args.vehicle}, {controller.name}, "
                                                     f"{sea_from_sitl_args(spec['sitl_args'])}")
    wall = clock.wall() - t0
    print(f"companion demo: {args.vehicle} in the SITL at {args.speedup:g}x, {' '.join(spec['sitl_args'])}, "
          f"{sum(s['duration_s'] for s in spec['steps'])} s mission in {wall:.1f} s wall")
    print_table(rows)
    tick = stats["tick_us"]
    print(f"loop: {stats['ticks']} ticks, {stats['overruns']} overruns, tick median {tick['median']:.0f} us, "
          f"p99 {tick['p99']:.0f} us")
    (out / "report.json").write_text(json.dumps(_strict({"rows": rows, "loop": stats, "wall_s": round(wall, 1),
                                                         "null": "never settled within the step, or no data"}),
                                                indent=1, allow_nan=False))
    print("wrote " + ", ".join(str(p) for p in pngs) + f", {out / 'companion.csv'}, {out / 'companion.tlog'}, "
          f"{out / 'report.json'}")
    failed = [f"{r['step']} ({r['quantity']})" for r in rows if not r["passed"]]
    if failed:
        print(f"companion demo: FAILED its targets: {', '.join(failed)}", file=sys.stderr)
        return 1
    print("companion demo: every row meets its target")
    return 0


def _strict(value):
    """Strict JSON: infinities and NaN become null (the report says what null means)."""
    if isinstance(value, dict):
        return {k: _strict(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_strict(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, np.generic):
        return _strict(value.item())
    return value
