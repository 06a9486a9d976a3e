"""``sitl demo``: the simulator on its own (``scripts/demo`` runs ``companion demo``, not this):
reproduce seed 002's identification tables on the simulated mu_asv and show the other
vehicles' open-loop behaviour in wind and waves."""
from __future__ import annotations

import math

from companion.config.vehicle import load_vehicle
from companion.frames import EAST, NORTH
from sitl.environment import EnvironmentConfig
from sitl.step_response import step_tests, summarize
from sitl.vessel import Vessel


def _report_identification() -> None:
    fits = step_tests(load_vehicle("mu_asv"))
    print("seed 002 step tests on the simulated mu_asv (eq. (8) fitted to distance, eq. (7) to yaw rate)")
    print(f"{'test':<14}{'gain':>8}{'E':>10}{'E/gain':>10}{'tau s':>8}{'R^2':>8}")
    for f in fits:
        print(f"{f.test:<14}{f.input_gain:>8.3f}{f.fit.gain_e:>10.2f}{f.e_per_gain:>10.2f}"
              f"{f.fit.time_constant_s:>8.2f}{f.fit.r_squared:>8.4f}")
    print(f"\n{'average':<14}{'E/gain':>10}{'paper':>10}{'err %':>8}{'tau s':>8}{'paper':>8}{'err %':>8}")
    for test, s in summarize(fits).items():
        print(f"{test:<14}{s['e_per_gain']:>10.2f}{s['paper_e_per_gain']:>10.2f}{s['e_error_pct']:>8.1f}"
              f"{s['tau_s']:>8.2f}{s['paper_tau_s']:>8.2f}{s['tau_error_pct']:>8.1f}")


def _report_drift() -> None:
    env = EnvironmentConfig(wind_speed_m_s=10.0, wind_from_deg=90.0, gust_std_m_s=1.0, wave_hs_m=0.3,
                            current_speed_m_s=0.2, current_to_deg=0.0)
    print("\nopen loop, neutral outputs, 60 s in 10 m/s wind from east, 0.3 m waves, 0.2 m/s current to north")
    print(f"{'vehicle':<12}{'north m':>9}{'east m':>9}{'drift m/s':>10}")
    for name in ("touristant", "mu_asv", "otter"):
        v = load_vehicle(name)
        s = Vessel(v, env, seed=7)
        neutral = [1500.0] * len(v.actuators)
        for _ in range(6000):
            x = s.step(neutral)
        print(f"{name:<12}{x[NORTH]:>9.2f}{x[EAST]:>9.2f}{math.hypot(x[NORTH], x[EAST]) / s.time_s:>10.3f}")


def run_demo(args) -> int:
    _report_identification()
    _report_drift()
    return 0


def add_demo_parser(sub) -> None:
    p = sub.add_parser("demo", help="seed 002 identification table of the simulated mu_asv and each vehicle's "
                                    "drift in wind (the closed-loop demo is companion demo / scripts/demo)")
    p.set_defaults(func=run_demo)
