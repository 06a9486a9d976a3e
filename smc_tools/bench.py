"""``companion bench``: the control tick over the real MAVLink path, at 50 and 100 Hz;
``companion bench --pipeline``: the pure pipeline alone, in one process.

The bundled SITL runs in real time as its own process (mu_asv, station keeping in wind and
waves); the companion connects over UDP and drives it on the wall clock.  Reported per rate:
tick = the work of one period (link drain and decode, estimation, safety, control,
allocation, encoding and sending; the log row is outside it), pipeline = the pure pipeline's part
of it (guidance, control, allocation), tick_over_pipeline = their ratio (what a slower boat
computer keeps), period jitter = |actual period - nominal|,
overruns, and the companion's CPU time as a share of one core.

``pipeline_bench``: ``Pipeline.tick`` (guidance, control, allocation) timed on the navigation
estimates of a lockstep closed loop of the same boat in the same sea (the SITL's sensor noise
through the companion's estimator), replayed on a fresh pipeline several times: no SITL process,
no link, no sleeps, so the figure is the code's own, hot, and repeatable to a few per cent on a
shared machine (the 50 Hz bench's pipeline figure also carries the CPU's wake-up after each
sleep: 2.5-3.5 times this on the development VM).  Per repeat the median over the ticks; reported
their median and minimum (other work on the machine only adds), and the median p99.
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


def pipeline_bench(seconds: float = 60.0, repeats: int = 7) -> dict:
    import numpy as np

    from companion.pipeline import Pipeline
    from sitl.closed_loop import SensorNoise, run_closed_loop
    from sitl.environment import EnvironmentConfig

    vehicle = load_vehicle("mu_asv")
    controller = load_controller("mu_asv_station")
    mission = parse_mission({"name": "bench", "steps": [{"duration_s": seconds, "hold": "here", "heading_deg": 0}]},
                            "<bench>")

    class Recorded(Pipeline):
        """Records each tick's inputs (the estimates the closed loop gave it)."""

        def __init__(self):
            super().__init__(vehicle, controller, mission)
            self.inputs = []

        def tick(self, nav, now_s, dt):
            self.inputs.append((nav, now_s, dt))
            return super().tick(nav, now_s, dt)

    recorded = Recorded()
    run_closed_loop(vehicle, vehicle, controller, mission,
                    EnvironmentConfig(wind_speed_m_s=10.0, wind_from_deg=0.0, wave_hs_m=0.3), seed=1,
                    sensors=SensorNoise(), pipeline=recorded)
    medians, p99s = [], []
    clock = WallClock().wall   # monotonic, ns resolution
    for _ in range(repeats):
        pipe, ticks_us = Pipeline(vehicle, controller, mission), []
        for nav, now_s, dt in recorded.inputs:
            t0 = clock()
            pipe.tick(nav, now_s, dt)
            ticks_us.append((clock() - t0) * 1e6)
        medians.append(float(np.median(ticks_us)))
        p99s.append(float(np.percentile(ticks_us, 99)))
    return {"scenario": "mu_asv, mu_asv_station, hold, wind 10 m/s, waves 0.3 m, SITL sensor noise",
            "ticks": len(recorded.inputs), "repeats": repeats,
            "pipeline_us": {"median": round(float(np.median(medians)), 1), "min": round(min(medians), 1),
                            "p99": round(float(np.median(p99s)), 1)}}
