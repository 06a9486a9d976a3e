"""``companion demo`` (what ``scripts/demo`` runs): the bundled SITL as its own process, the
companion over UDP, a built-in mission (speed step, heading steps, station keeping in wind
and waves), then a report table and PNGs of the responses and the track."""
from __future__ import annotations

import json
import math
import re
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from companion.config.controller import load_controller
from companion.config.mission import parse_mission
from companion.metrics import hold_metrics, step_metrics
from companion.plot import plot_log, read_log, sea_from_sitl_args
from companion.runtime.app import Companion
from companion.runtime.clock import VehicleClock
from companion.runtime.link import AutopilotLink

WIND_FROM_DEG = 0.0
DEMOS = {
    "mu_asv": {
        "controller": "mu_asv_station",
        "sitl_args": ["--wind", f"10,{WIND_FROM_DEG:g}", "--waves", "0.3"],
        "steps": [
            {"name": "speed step", "duration_s": 60, "surge_m_s": 0.5, "heading_deg": 0},
            {"name": "heading +30", "duration_s": 30, "surge_m_s": 0.3, "heading_deg": 30},
            {"name": "heading 0", "duration_s": 30, "surge_m_s": 0.3, "heading_deg": 0},
            {"name": "station keeping", "duration_s": 120, "hold": "here", "heading_deg": WIND_FROM_DEG},
        ],
    },
    "touristant": {
        "controller": "touristant_surge_heading",
        "sitl_args": ["--wind", "8,30", "--waves", "0.3"],
        "steps": [
            {"name": "speed step", "duration_s": 60, "surge_m_s": 2.0, "heading_deg": 0},
            {"name": "heading +90", "duration_s": 40, "surge_m_s": 2.0, "heading_deg": 90},
            {"name": "heading 0", "duration_s": 40, "surge_m_s": 2.0, "heading_deg": 0},
        ],
    },
}


def start_sitl(vehicle: str, speedup: float, extra: list[str]) -> tuple[subprocess.Popen, int]:
    proc = subprocess.Popen([sys.executable, "-m", "sitl.cli", "run", "--vehicle", vehicle, "--speedup", str(speedup),
                             "--mavlink", "udpin:127.0.0.1:0", "--exit-after", "300", *extra],
                            stdout=subprocess.PIPE, text=True)
    port = None
    for line in proc.stdout:
        if m := re.match(r"sitl: udpin 127\.0\.0\.1:(\d+)", line):
            port = int(m.group(1))
        if line.startswith("sitl: ready"):
            break
    if port is None:
        proc.kill()
        raise RuntimeError("the SITL did not start")
    return proc, port


def report(log_csv: Path, steps: list[dict]) -> list[dict]:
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
            settle = ts >= ts[0] + 30.0
            herr = (c["heading_rad"][sel] - c["sp_heading_rad"][sel].astype(float) + math.pi) % (2 * math.pi) - math.pi
            hm = hold_metrics(c["north_m"][sel][settle] - hn[settle], c["east_m"][sel][settle] - he[settle], herr[settle])
            rows.append({"step": s["name"], "quantity": "hold", **{k: round(v, 3) for k, v in hm.items()}})
            continue
        if s.get("surge_m_s") is not None and s["surge_m_s"] != prev_speed:
            m = step_metrics(ts, c["surge_m_s"][sel], prev_speed, s["surge_m_s"], band_pct=5.0)
            rows.append({"step": s["name"], "quantity": "surge m/s", "target": s["surge_m_s"],
                         "steady_error_pct": round(m.steady_error_pct, 2), "settling_time_s": round(m.settling_time_s, 1),
                         "overshoot_pct": round(m.overshoot_pct, 1)})
            prev_speed = s["surge_m_s"]
        if isinstance(s.get("heading_deg"), (int, float)):
            h = np.degrees(np.unwrap(c["heading_rad"][sel]))
            start = prev_heading if prev_heading is not None else h[0]
            if abs(s["heading_deg"] - start) > 1.0:
                m = step_metrics(ts, h, start, s["heading_deg"], band_abs=2.0)
                rows.append({"step": s["name"], "quantity": "heading deg", "target": s["heading_deg"],
                             "steady_error_pct": round(m.steady_error_pct, 2),
                             "settling_time_s": round(m.settling_time_s, 1), "overshoot_pct": round(m.overshoot_pct, 1)})
            prev_heading = s["heading_deg"]
    return rows


def run_demo(args) -> int:
    spec = DEMOS.get(args.vehicle)
    if spec is None:
        print(f"companion demo: no built-in mission for {args.vehicle}; choose {', '.join(DEMOS)}", file=sys.stderr)
        return 2
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    from companion.cli import load_vehicle_any
    vehicle = load_vehicle_any(args.vehicle)
    controller = load_controller(spec["controller"])
    # the overrun watchdog guards a stalled loop; against a SITL at N x its periods are 1/N of
    # the wall time, so keep the boat's wall-clock budget (3 periods = 60 ms at 50 Hz)
    overrun_periods = min(100.0, controller.safety.overrun_periods * max(1.0, args.speedup))
    mission = parse_mission({"name": f"demo {args.vehicle}", "steps": spec["steps"]}, "<built-in demo mission>")
    t0 = time.monotonic()
    sitl, port = start_sitl(args.vehicle, args.speedup, spec["sitl_args"])
    clock = VehicleClock(args.speedup)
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
    rows = report(out / "companion.csv", spec["steps"])
    pngs = plot_log(out / "companion.csv", out, title=f"companion demo: {args.vehicle}, {controller.name}, "
                                                     f"{sea_from_sitl_args(spec['sitl_args'])}")
    wall = time.monotonic() - t0
    print(f"companion demo: {args.vehicle} in the SITL at {args.speedup:g}x, {spec['sitl_args']}, "
          f"{sum(s['duration_s'] for s in spec['steps'])} s mission in {wall:.1f} s wall")
    print("steady error: mean of the last 25 % of a step against its target, % of the step size; settling: "
          "stays within 5 % (speed) or 2 deg (heading); hold: after 30 s")
    print(f"{'step':<18}{'quantity':<13}{'target':>8}{'steady err %':>14}{'settling s':>12}{'overshoot %':>13}")
    for r in rows:
        if r["quantity"] == "hold":
            print(f"{r['step']:<18}{'hold':<13}  p95 distance {r['p95_distance_m']} m, within 1 m {100 * r['share_within_1m']:.0f} %, "
                  f"p95 heading error {r['p95_heading_err_deg']} deg")
        else:
            print(f"{r['step']:<18}{r['quantity']:<13}{r['target']:>8}{r['steady_error_pct']:>14}"
                  f"{r['settling_time_s']:>12}{r['overshoot_pct']:>13}")
    print(f"loop: {json.dumps(stats)}")
    print("wrote " + ", ".join(str(p) for p in pngs) + f", {out / 'companion.csv'}, {out / 'companion.tlog'}")
    (out / "report.json").write_text(json.dumps({"rows": rows, "loop": stats, "wall_s": wall}, indent=1))
    return 0
