"""The surge loop's coupling feed-forward at the drive's pace (``surge.coupling_filter_s``): the
Coriolis force (m + X_vr) v r of wave-frequency sway and yaw does not reach a slow drive, a
steady turn's does (pure: the mu_asv's loop on a prescribed motion, 50 Hz)."""
import math
from dataclasses import replace

import numpy as np

from companion.config.controller import load_controller
from companion.config.vehicle import load_vehicle
from companion.estimation import NavEstimate
from companion.guidance import Setpoint
from companion.profiles import ControlInternal, control
from companion.vehicle_model import PhysicalModel

DT = 0.02
WAVE_RAD_S = 3.0   # the encounter frequency of campaign case 143 (quartering seas at 1 m/s)


def _surge_force_n(coupling_filter_s: float, sway_m_s, yaw_rate_rad_s, seconds: float = 60.0) -> np.ndarray:
    cfg = load_controller("mu_asv_station")
    cfg = replace(cfg, surge=replace(cfg.surge, coupling_filter_s=coupling_filter_s))
    model = PhysicalModel.from_vehicle(load_vehicle("mu_asv"))
    sp = Setpoint(step_index=0, neutral=False, surge_m_s=1.0)
    internal, out, u = ControlInternal(surge_ref=1.0), [], 1.0
    for k in range(int(seconds / DT)):
        t = k * DT
        v, r = sway_m_s(t), yaw_rate_rad_s(t)
        nav = NavEstimate(x=(0.0, 0.0, u, v), yaw_rate_rad_s=r, fix_surge_m_s=u)
        cmd, internal, _ = control(cfg.profile, model, cfg, nav, sp, internal, DT)
        x_n = cmd.tau[0]
        internal = replace(internal, applied={"X": x_n})   # a drive with no lag, on the file's own hull
        u += DT * (model.surge_terms(u, v, r) + x_n) / model.m11
        out.append(x_n)
    return np.array(out[len(out) // 2:])   # the second half: the observer has settled


def test_the_shipped_mu_asv_file_filters_its_coupling_at_the_drives_pace():
    assert load_controller("mu_asv_station").surge.coupling_filter_s == 2.0
    assert load_controller("otter_surge_heading").surge.coupling_filter_s == 0.0   # default: as before


def test_wave_frequency_sway_and_yaw_leave_the_surge_force_alone_and_its_mean_stays():
    def sway(t):
        return 0.4 * math.sin(WAVE_RAD_S * t)

    def yaw(t):
        return 0.6 * math.sin(WAVE_RAD_S * t + 0.5)

    raw, slow = _surge_force_n(0.0, sway, yaw), _surge_force_n(2.0, sway, yaw)
    # the product v r swings at twice the wave frequency: the 2 s filter keeps 1 / |1 + 12j| of it
    assert np.std(slow) < 0.15 * np.std(raw), (np.std(raw), np.std(slow))
    # and keeps its mean (v r = 0.12 cos(0.5) on average): the drag in the turn is still fed forward
    assert abs(np.mean(slow) - np.mean(raw)) < 0.05 * abs(np.mean(raw)), (np.mean(raw), np.mean(slow))


def test_a_steady_turn_gets_the_same_feed_forward_once_the_filter_has_settled():
    raw = _surge_force_n(0.0, lambda t: 0.1, lambda t: 0.2)
    slow = _surge_force_n(2.0, lambda t: 0.1, lambda t: 0.2)
    assert np.allclose(slow, raw, rtol=1e-3, atol=1e-3), (raw[-1], slow[-1])
