"""The REAL ArduPilot Rover firmware (``../shared/ardupilot``) flying our hulls through ``sitl
bridge``: it arms and holds MANUAL, its EKF follows the plant's truth in wind and waves, a
throttle step answers as in our own SITL, and a firmware restart mid-run is survived.

Skipped with the reason when that folder is absent.  Instances -I 20..23 (TCP 5960.., JSON UDP
9202..), each in a temporary folder, stopped by PID.  5x real time: the firmware waits for each
of the bridge's replies (lockstep), so the bridge's step time is what paces it.  10x passed
(66-76 s instead of ~105 s beside a CPU hog, the throttle step's and the EKF's figures as at
5x), but doubles the bridge's CPU load early in the suite beside the wall-clock tests: kept at 5x.
"""
from __future__ import annotations

import fcntl
import os

import numpy as np
import pytest

from smc_tools.bridged_firmware import BridgedFirmware, ardupilot_dir, read_truth
from tests.sitl.bridge.pilot import Pilot, gpi_ned, wrap_deg
from tests.sitl.sitl_process import gcs_env

pytestmark = [pytest.mark.integration, pytest.mark.firmware,
              pytest.mark.skipif(ardupilot_dir() is None, reason="the real ArduPilot SITL firmware is not here "
                                 "(../shared/ardupilot/run-sitl relative to the repository, or /work/shared/ardupilot)")]
SPEEDUP = 5.0
SEA = ["--wind", "5,0", "--waves", "0.2"]     # the demo's sea
MANUAL = 0


def _truth_at(truth: dict, key: str, t: np.ndarray, wrap: bool = False) -> np.ndarray:
    tt, y = np.asarray(truth["time_s"]), np.asarray(truth[key])
    if wrap:
        y = np.degrees(np.unwrap(np.radians(y)))
    return np.interp(t, tt, y)


def _p95_best_lag(t: np.ndarray, est: np.ndarray, truth: dict, key: str, wrap: bool = False) -> tuple[float, float]:
    """p95 |estimate - truth| at the time shift (within +-0.15 s: the firmware's sensor filters and
    its 50 Hz loop) that fits best, and that shift."""
    best = (np.inf, 0.0)
    for lag in np.arange(-0.15, 0.151, 0.01):
        err = est - _truth_at(truth, key, t + lag, wrap)
        if wrap:
            err = wrap_deg(err)
        best = min(best, (float(np.percentile(np.abs(err), 95)), float(lag)))
    return best


def _holds_manual_armed(pilot: Pilot, since_s: float) -> None:
    after = [(mode, armed) for t, mode, armed in pilot.modes if t >= since_s]
    assert after and all(mode == MANUAL and armed for mode, armed in after), after[-5:]


def test_firmware_arms_holds_manual_and_its_ekf_follows_the_plant_in_wind_and_waves(tmp_path):
    """Driven 90 s in 5 m/s wind and 0.2 m waves (ahead, a turn, ahead).  Bounds: position p95
    0.5 m (SITL's GPS and the EKF's GPS-lag handling; measured 0.06 m), ground speed p95 0.15 m/s
    (waves swing it +-0.3 m/s at ~2 s; measured 0.08), yaw p95 3 deg (the compass is simulated from
    our attitude through the world magnetic model: a ~1.3 deg bias; measured 1.6), yaw rate p95
    3 deg/s at the best shift within 0.15 s (measured 0.8 deg/s, shift 0.05 s: gyro filtering)."""
    with BridgedFirmware("mu_asv", 20, tmp_path, SPEEDUP, SEA, env=gcs_env(tmp_path)) as bf:
        pilot = Pilot(bf.url)
        armed_s = pilot.arm()
        pilot.drive(90.0, lambda t: {3: 1800, 1: 1600 if 30 <= t < 45 else 1500})
        pilot.close()
        stats = bf.stop()
        truth = read_truth(bf.truth_csv)
    assert "EKF3 IMU0 is using GPS" in pilot.texts
    _holds_manual_armed(pilot, armed_s)
    assert stats["lost_frames"] == 0 and stats["resets"] == 0 and stats["bad_datagrams"] == 0
    assert stats["frame_rate_hz"] == 200   # params/firmware/mu_asv.parm SIM_RATE_HZ
    since = armed_s + 10.0   # past the EKF's first seconds on GPS (README: its GPS use may still change)

    gpi = pilot.series("GLOBAL_POSITION_INT", since)
    t = np.array([m.time_boot_ms / 1e3 for _, m in gpi])
    ned = np.array([gpi_ned(m) for _, m in gpi])
    pos_err = np.hypot(ned[:, 0] - _truth_at(truth, "north_m", t), ned[:, 1] - _truth_at(truth, "east_m", t))
    assert float(np.percentile(pos_err, 95)) <= 0.5
    # it was driven, not parked: the farthest point from the start (the 15 s turn brings the end
    # back by a varying amount: 18.7 m end to end in one run)
    travelled = float(np.max(np.hypot(*(ned - ned[0]).T)))
    assert travelled > 20.0, travelled
    speed = np.array([np.hypot(m.vx, m.vy) / 100.0 for _, m in gpi])
    speed_p95, _ = _p95_best_lag(t, speed, truth, "ground_speed_m_s")
    assert speed_p95 <= 0.15

    att = pilot.series("ATTITUDE", since)
    ta = np.array([m.time_boot_ms / 1e3 for _, m in att])
    yaw_p95, _ = _p95_best_lag(ta, np.degrees([m.yaw for _, m in att]), truth, "heading_deg", wrap=True)
    rate_p95, rate_lag = _p95_best_lag(ta, np.degrees([m.yawspeed for _, m in att]), truth, "yaw_rate_deg_s")
    assert yaw_p95 <= 3.0 and rate_p95 <= 3.0 and abs(rate_lag) < 0.15
    turn = _truth_at(truth, "yaw_rate_deg_s", ta)
    assert np.max(np.abs(turn)) > 10.0   # the turn happened
    assert np.max(np.abs(np.degrees([m.roll for _, m in att]))) < 1.0   # a 3-DOF hull: no roll, no pitch

    hud = pilot.series("VFR_HUD", since)
    th = np.array([t for t, _ in hud])
    hud_speed_p95, _ = _p95_best_lag(th, np.array([m.groundspeed for _, m in hud]), truth, "ground_speed_m_s")
    hud_heading_p95, _ = _p95_best_lag(th, np.array([m.heading for _, m in hud], float), truth, "heading_deg", wrap=True)
    assert hud_speed_p95 <= 0.2 and hud_heading_p95 <= 3.5   # VFR_HUD heading is whole degrees
    print(f"EKF vs plant: position p95 {np.percentile(pos_err, 95):.3f} m, speed p95 {speed_p95:.3f} m/s, "
          f"yaw p95 {yaw_p95:.2f} deg, yaw rate p95 {rate_p95:.2f} deg/s (shift {rate_lag:+.2f} s), VFR_HUD "
          f"{hud_speed_p95:.3f} m/s / {hud_heading_p95:.1f} deg; bridge {stats}")


def _sitl_run_throttle_step(vehicle: str, throttle_us: int, seconds: float) -> tuple[np.ndarray, np.ndarray, int]:
    """Our own SITL (``sitl run``'s Autopilot, in process, 100 Hz): armed in MANUAL, RC3 stepped.
    RC3 calibrated as run-sitl's rover.parm does (RC3_MIN 1000, RC3_MAX 2000; this SITL's default
    is 1100-1900), i.e. ``sitl run --param RC3_MIN=1000 --param RC3_MAX=2000``."""
    from tests.sitl.autopilot.harness import make
    ap, link, gcs = make(vehicle)
    assert ap.params.set("RC3_MIN", 1000) and ap.params.set("RC3_MAX", 2000)
    for _ in range(100):
        ap.step()
    assert gcs.command(400, 1).result == 0
    t, u = [], []
    start = ap.now_s
    while ap.now_s - start < seconds:
        if ap._step_count % 10 == 0:
            gcs.override(RC3=throttle_us)
        ap.step()
        t.append(ap.now_s - start)
        u.append(ap.vessel.state[4])
    return np.array(t), np.array(u), ap.outputs[0]


def _rise(t: np.ndarray, u: np.ndarray, final: float, share: float) -> float:
    return float(t[int(np.argmax(u >= share * final))])


def test_throttle_step_answers_as_in_our_own_sitl(tmp_path):
    """RC3 1700 us in MANUAL on the mu_asv, calm water: the firmware's mixer (skid steering, SERVO1/2)
    and our SITL's give the same mains PWM (1500 + 400 x 170 / 470: RC3 1000-2000 with a 30 us dead
    zone; ours rounds to 1645, ArduPilot to 1644), and the plant's surge the same response: final
    speed within 1 % (1 us of T200 near 1644 us is 0.9 % of thrust, 0.45 % of speed), the times to
    50 % and 90 % of each one's final speed within 0.5 s (ArduPilot ramps the throttle at MOT_SLEWRATE 100 %/s: 0.36 s
    to 36 %, a 0.18 s mean delay our SITL does not have)."""
    seconds = 60.0
    with BridgedFirmware("mu_asv", 21, tmp_path, SPEEDUP, env=gcs_env(tmp_path)) as bf:
        pilot = Pilot(bf.url)
        pilot.arm()
        pilot.drive(seconds + 5.0, lambda t: {3: 1700})
        pilot.close()
        bf.stop()
        truth = read_truth(bf.truth_csv)
    pwm = np.asarray(truth["main_port_pwm_us"])
    k0 = int(np.argmax(pwm > 1500))
    t_fw = np.asarray(truth["time_s"][k0:]) - truth["time_s"][k0]
    u_fw = np.asarray(truth["surge_m_s"][k0:])
    t_ref, u_ref, pwm_ref = _sitl_run_throttle_step("mu_asv", 1700, seconds)
    fw_pwm = float(np.median(pwm[k0 + 500:]))
    assert fw_pwm == pytest.approx(pwm_ref, abs=1.5), (fw_pwm, pwm_ref)
    final_fw = float(np.interp(seconds, t_fw, u_fw))
    final_ref = float(u_ref[-1])
    assert final_ref > 0.5 and final_fw == pytest.approx(final_ref, rel=0.01)
    rise = {share: (_rise(t_fw, u_fw, final_fw, share), _rise(t_ref, u_ref, final_ref, share)) for share in (0.5, 0.9)}
    for share, (fw, ref) in rise.items():
        assert abs(fw - ref) <= 0.5, (share, fw, ref)
    print(f"throttle step 1700 us: mains {fw_pwm:.0f} us (sitl run {pwm_ref} us); final surge {final_fw:.4f} m/s "
          f"(sitl run {final_ref:.4f}); 50 % at {rise[0.5][0]:.2f} s ({rise[0.5][1]:.2f}), 90 % at "
          f"{rise[0.9][0]:.2f} s ({rise[0.9][1]:.2f})")


def test_a_firmware_restart_mid_run_is_survived(tmp_path):
    """Driving, the firmware is killed and started again on the same instance: the bridge says
    so, puts the plant back at rest at home, and the new firmware boots, arms and drives on it
    with its EKF on the plant again."""
    with BridgedFirmware("mu_asv", 22, tmp_path, SPEEDUP, env=gcs_env(tmp_path)) as bf:
        pilot = Pilot(bf.url)
        pilot.arm()
        pilot.drive(20.0, lambda t: {3: 1800})
        pilot.close()
        moved = read_truth(bf.truth_csv)["north_m"][-1]
        bf.restart_firmware()
        pilot = Pilot(bf.url)
        armed_s = pilot.arm()
        pilot.drive(30.0, lambda t: {3: 1800})
        pilot.close()
        stats = bf.stop()
        err = bf.bridge_err()
        truth = read_truth(bf.truth_csv)
        assert bf.bridge.returncode == 0
    assert moved > 2.0
    assert stats["resets"] == 1 and stats["bad_datagrams"] == 0, stats
    assert "firmware restarted (" in err and "plant reset to the start" in err
    restart = int(np.argmax(np.diff(truth["time_s"]) < 0)) + 1
    after = {k: v[restart:] for k, v in truth.items()}
    assert after["time_s"][0] < 0.1 and abs(after["north_m"][0]) < 1e-3   # from rest at home
    gpi = pilot.series("GLOBAL_POSITION_INT", armed_s + 5.0)
    t = np.array([m.time_boot_ms / 1e3 for _, m in gpi])
    ned = np.array([gpi_ned(m) for _, m in gpi])
    pos_err = np.hypot(ned[:, 0] - _truth_at(after, "north_m", t), ned[:, 1] - _truth_at(after, "east_m", t))
    assert float(np.percentile(pos_err, 95)) <= 0.5 and ned[-1][0] > 2.0
    _holds_manual_armed(pilot, armed_s)


@pytest.fixture
def instance_23(tmp_path_factory):
    """The three parameter files share -I 23 (TCP 5990, JSON UDP 9232): the suite's workers take
    tests two at a time and may start two of them at once (the second then finds the ports taken),
    so each waits here for the one before it; the lock is the session's, in the workers' shared
    temporary folder, released when its file closes."""
    root = tmp_path_factory.getbasetemp()
    if os.environ.get("PYTEST_XDIST_WORKER"):
        root = root.parent
    with open(root / "firmware-I23.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        yield 23


@pytest.mark.parametrize("vehicle", ["mu_asv", "otter", "touristant"])
def test_each_firmware_parameter_file_gives_a_working_boat(tmp_path, vehicle, instance_23):
    """params/firmware/<vehicle>.parm on the real firmware: the values are taken (read back),
    the boat arms in MANUAL, throttle ahead drives it ahead, steering right turns it to starboard
    (positive yaw rate), on the plant's truth."""
    from sitl.bridge.plant import servo_map
    from companion.config.vehicle import load_vehicle
    with BridgedFirmware(vehicle, instance_23, tmp_path, SPEEDUP, env=gcs_env(tmp_path)) as bf:
        pilot = Pilot(bf.url)
        wanted = {"FRAME_CLASS": 2, "MAV_GCS_SYSID": 255, "SIM_RATE_HZ": 200,
                  **{f"SERVO{l.channel}_FUNCTION": l.function for l in servo_map(load_vehicle(vehicle))}}
        got = {}
        for name in wanted:
            pilot.c.mav.param_request_read_send(1, 1, name.encode(), -1)
            m = pilot.c.recv_match(type="PARAM_VALUE", blocking=True, timeout=5,
                                   condition=f"PARAM_VALUE.param_id == '{name}'")
            got[name] = None if m is None else round(m.param_value)
        assert got == wanted
        armed_s = pilot.arm()
        pilot.drive(20.0, lambda t: {3: 1700})
        ahead = read_truth(bf.truth_csv)
        pilot.drive(10.0, lambda t: {3: 1700, 1: 1700})
        pilot.close()
        bf.stop()
        truth = read_truth(bf.truth_csv)
    _holds_manual_armed(pilot, armed_s)
    assert ahead["surge_m_s"][-1] > 0.3 and ahead["north_m"][-1] > 2.0
    turn = np.asarray(truth["yaw_rate_deg_s"][len(ahead["time_s"]) + 100:])
    assert turn.mean() > 2.0, turn.mean()
