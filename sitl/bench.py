"""``sitl bench``: throughput of the dynamics library, single vehicle and batch.

Every step includes thrusters, gusty wind, waves and current.  Each figure is the median
of several timed repeats (the machine is shared); steps_per_s counts vehicle-steps.
"""
from __future__ import annotations

import statistics
import time

import numpy as np

from companion.config.vehicle import load_vehicle
from sitl.environment import EnvironmentConfig
from sitl.vessel import Vessel, VesselBatch

BENCH_ENVIRONMENT = EnvironmentConfig(wind_speed_m_s=10.0, wind_from_deg=30.0, gust_std_m_s=1.5,
                                      wave_hs_m=0.5, current_speed_m_s=0.3, current_to_deg=90.0)
VEHICLES = ("auv_2dof", "touristant", "mu_asv", "otter")


def _median_rate(run, steps: int, vehicles: int, repeats: int) -> float:
    rates = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        run(steps)
        rates.append(steps * vehicles / (time.perf_counter() - t0))
    return statistics.median(rates)


def bench(vehicles=VEHICLES, sizes=(1, 100, 10_000), repeats: int = 5) -> list[dict]:
    records = []
    for name in vehicles:
        v = load_vehicle(name)
        pwm_one = [1650.0] * len(v.actuators)
        single = Vessel(v, BENCH_ENVIRONMENT, seed=1)

        def run_single(steps, s=single, p=pwm_one):
            for _ in range(steps):
                s.step(p)
        rate = _median_rate(run_single, 2000, 1, repeats)
        records.append({"vehicle": name, "n": 1, "mode": "single", "steps_per_s": round(rate, 1),
                        "us_per_step": round(1e6 / rate, 2)})
        for n in sizes:
            batch = VesselBatch(v, n=n, environments=BENCH_ENVIRONMENT, seeds=list(range(n)))
            pwm = np.full((n, len(v.actuators)), 1650.0)

            def run_batch(steps, b=batch, p=pwm):
                for _ in range(steps):
                    b.step(p)
            steps = max(20, min(2000, 200_000 // n))
            rate = _median_rate(run_batch, steps, n, repeats)
            records.append({"vehicle": name, "n": n, "mode": "batch", "steps_per_s": round(rate, 1)})
    return records
