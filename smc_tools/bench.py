"""``companion bench``: the control tick over the real MAVLink path, at 50 and 100 Hz.

The bundled SITL runs in real time as its own process (mu_asv, station keeping in wind and
waves); the companion connects over UDP and drives it on the wall clock.  Reported per rate:
tick = the work of one period (link drain and decode, estimation, safety, control,
allocation, encoding and sending; the log row is outside it), pipeline = the pure pipeline's part
of it (guidance, control, allocation), tick_over_pipeline = their ratio (what a slower boat
computer keeps), period jitter = |actual period - nominal|,
overruns, and the companion's CPU time as a share of one core.
"""
from __future__ import annotations

import resource

from companion.config.controller import load_controller
from companion.config.mission import parse_mission
from companion.config.vehicle import load_vehicle
from companion.runtime.app import Companion
from companion.runtime.clock import WallClock
from companion.runtime.link import AutopilotLink
from smc_tools.sitl_process import start_sitl


def _cpu_s() -> float:
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def bench(seconds: float = 10.0, rates=(50.0, 100.0)) -> list[dict]:
    records = []
    vehicle = load_vehicle("mu_asv")
    controller = load_controller("mu_asv_station")
    for rate in rates:
        mission = parse_mission({"name": "bench", "steps": [{"duration_s": seconds + 5, "hold": "here",
                                                            "heading_deg": 0}]}, "<bench>")
        sitl, port = start_sitl("mu_asv", 1.0, ["--wind", "10,0", "--waves", "0.3"])
        clock = WallClock()
        link = AutopilotLink(f"udpout:127.0.0.1:{port}", clock)
        try:
            app = Companion(link, clock, vehicle, controller, mission, rate_hz=rate, arm=True, set_override_timeout=True)
            app.connect()
            cpu0, wall0 = _cpu_s(), clock.wall()
            stats = app.run(max_duration_s=seconds)
            cpu = (_cpu_s() - cpu0) / (clock.wall() - wall0) * 100.0
            app.disarm()
        finally:
            link.close()
            sitl.terminate()
            sitl.wait(10)
        records.append({"rate_hz": rate,
                        "tick_us": {k: round(v, 1) for k, v in stats["tick_us"].items()},
                        "period_jitter_us": {k: round(v, 1) for k, v in stats["period_jitter_us"].items()},
                        "overruns": stats["overruns"], "cpu_percent": round(cpu, 2), "ticks": stats["ticks"],
                        "pipeline_us": {k: round(v, 1) for k, v in stats["pipeline_us"].items()},
                        "tick_over_pipeline": {k: round(v, 2) for k, v in stats["tick_over_pipeline"].items()}})
    return records
