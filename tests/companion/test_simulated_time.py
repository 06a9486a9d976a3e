"""The companion and the simulated autopilot in one process on simulated time (``sim_world``):
the failsafe, the resync after a lost link and the pilot's takeover with exact latencies, and
the tick's record.  No processes, no sockets, no sleeps: a second job on the machine changes
nothing here.  ``test_manual_and_failsafes.py`` keeps the same scenarios over real sockets as
smoke tests."""
import math
from dataclasses import replace

import numpy as np
import pytest
import yaml
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from companion.config.controller import load_controller
from companion.config.joystick import load_joystick
from companion.config.mission import parse_mission
from companion.config.vehicle import load_vehicle
from companion.frames import EAST, HEADING, NORTH
from companion.pipeline import Pipeline
from companion.runtime.engage import ControlMode
from companion.safety import State
from sitl.environment import EnvironmentConfig
from smc_tools.demo import HOLD_SETTLE_S
from tests.companion.sim_world import MemoryGcs, SimWorld

TICK_S = 0.02   # 50 Hz


def test_link_drop_releases_and_resumes_exactly():
    w = SimWorld(params={"RC_OVERRIDE_TIME": 1})
    t_drop, t_back = 20.0, 23.0
    w.at(t_drop, lambda: setattr(w, "cut", True))
    w.at(t_back, lambda: setattr(w, "cut", False))
    w.run(30.0)
    assert w.first(lambda r: r.safety == State.ACTIVE, 0.0).t_s < 5.0
    neutral = w.first(lambda r: r.safety == State.NEUTRAL, t_drop).t_s
    released = w.first(lambda r: r.safety == State.RELEASED, t_drop).t_s
    resumed = w.first(lambda r: r.safety == State.ACTIVE, t_back).t_s
    sitl_neutral = w.first_output(lambda o: o[0] == 1500, t_drop)
    driving = w.first_output(lambda o: o[0] > 1600, t_back)
    # attitude older than 0.5 s is a fault on the next tick, then neutral for 0.3 s, then release
    assert 0.5 < neutral - t_drop <= 0.5 + TICK_S
    assert released - neutral == pytest.approx(0.3, abs=1e-6)
    # the autopilot lets go RC_OVERRIDE_TIME (1 s) after the last override it received
    assert 1.0 < sitl_neutral - t_drop <= 1.0 + TICK_S + 0.01
    # the first attitude after the link returns clears the faults; auto resume after a 2 s hold-off
    assert 2.0 <= resumed - t_back <= 2.0 + 2 * TICK_S
    assert driving - resumed <= 0.2
    assert w.app.resyncs == 1 and w.app.stop_reason == "duration reached"


def test_pilot_switch_outranks_the_companion_exactly():
    w = SimWorld(pilot_channel=6, params={"RC_OVERRIDE_TIME": 1})
    w.app.safety_params = replace(w.app.safety_params, resume="hold")   # --resume hold
    t_switch = 10.0
    w.at(t_switch, lambda: w.ap.params.set("SIM_RC6", 2000))
    w.at(t_switch + 2.0, lambda: w.ap.params.set("SIM_RC6", 1000))
    w.run(15.0)
    released = w.first(lambda r: r.safety == State.RELEASED, t_switch)
    # RC_CHANNELS at 10 Hz, then the next tick: no neutral hold before the release
    assert released.t_s - t_switch <= 0.1 + TICK_S + 0.01
    assert not [r for r in w.records if t_switch < r.t_s < released.t_s and r.safety == State.NEUTRAL]
    assert w.app.safety_state.reasons == ("pilot has taken over (RC6 2000 us)",)
    assert w.records[-1].safety == State.RELEASED   # --resume hold: it stays out of the way


class _EndsOnFirstTick(Pipeline):
    def tick(self, nav, now, dt):
        out = super().tick(nav, now, dt)
        self.progress = replace(self.progress, done=True)
        return out


def test_a_mission_that_ends_on_its_first_tick_ends_cleanly(tmp_path):
    vehicle, controller = load_vehicle("otter"), load_controller("touristant_surge_heading")
    mission = parse_mission({"name": "m", "steps": [{"duration_s": 60, "surge_m_s": 1.0, "heading_deg": 0}]}, "<m>")
    w = SimWorld(params={"RC_OVERRIDE_TIME": 1}, pipeline=_EndsOnFirstTick(vehicle, controller, mission),
                 log_dir=tmp_path)
    w.run(10.0)
    assert w.app.stop_reason == "mission complete"
    last = w.records[-1]
    assert not last.alive and last.pwm is None
    rows = (tmp_path / "companion.csv").read_text().splitlines()
    ts = [r.split(",")[0] for r in rows[1:]]
    assert len(ts) == len(set(ts)) == len(w.records) - 1    # no row repeats; the ending tick sent nothing


@pytest.mark.parametrize("seed", [7, 8])
def test_station_keeping_under_loss_and_delay(seed):
    """A lossy radio: 20 % of the frames lost each way, 100 ms late, mu_asv holding station in 10
    m/s wind and 0.3 m waves for 150 s.  Judged as the demo and the campaign judge a hold, after
    HOLD_SETTLE_S (60 s: the 13.6 s drive needs a minute), against the plant's true position: p95
    within the nominal 1 m / 5 deg of the point and of the held heading (seeds 7, 8 measured 0.63 /
    0.76 m, 1.9 deg; the held heading within -5.9 .. +5.2 deg of the wind, asserted within 15), and
    the companion never let go.  Replaces the run over a lossy UDP proxy at 5x, whose machine stalls
    made one run in three or four 2-3.75 m off."""
    env = EnvironmentConfig(wind_speed_m_s=10.0, wind_from_deg=0.0, wave_hs_m=0.3)
    w = SimWorld(vehicle="mu_asv", controller="mu_asv_station", environment=env, seed=seed,
                 params={"RC_OVERRIDE_TIME": 1},
                 steps=[{"name": "hold", "duration_s": 150, "hold": "here", "heading_deg": 0}])
    w.loss, w.delay_s = 0.20, 0.100
    stats = w.run(150.0)
    t0 = w.t_start
    judged = [(t, s) for t, s in w.truth if t > t0 + HOLD_SETTLE_S]
    x = np.array([s for _, s in judged])
    start = next(s for t, s in w.truth if t >= t0)
    d = np.hypot(x[:, NORTH] - start[NORTH], x[:, EAST] - start[EAST])
    # against the heading the companion holds (its weathervane turns it), the tick before each sample
    ticks = [(r.t_s, r.diag["heading_sp"]) for r in w.records if "heading_sp" in r.diag]
    held = np.interp([t for t, _ in judged], [t for t, _ in ticks], np.unwrap([h for _, h in ticks]))
    h = np.degrees(np.abs((x[:, HEADING] - held + math.pi) % (2 * math.pi) - math.pi))
    held_deg = np.degrees((held + math.pi) % (2 * math.pi) - math.pi)
    print(f"lossy link: {w.lost} lost of {w.lost + w.passed}; p95 {np.percentile(d, 95):.2f} m, "
          f"{np.percentile(h, 95):.1f} deg; held {held_deg.min():.1f} .. {held_deg.max():.1f} deg; {stats['ticks']} ticks")
    assert 0.18 < w.lost / (w.lost + w.passed) < 0.22
    assert np.percentile(d, 95) <= 1.0 and np.percentile(h, 95) <= 5.0
    assert np.max(np.abs(held_deg)) <= 15.0          # the bow stays to the weather (wind from 0 deg)
    assert all(r.safety == State.ACTIVE for r in w.records if r.t_s > t0 + 5.0)


def test_ground_station_sticks_take_over_hand_back_bumpless_and_lapse_exactly(tmp_path):
    """QGroundControl's joystick as MANUAL_CONTROL at 25 Hz through the companion's --gcs endpoint:
    an untrusted system's toggle changes nothing; the trusted one's toggle is MANUAL on the next
    tick, its sticks drive; toggled back, AUTO slews from the sticks' outputs at the transfer's
    10 us a tick; MANUAL again, and once the station falls silent the lapse (0.5 s) is neutral on
    the next tick, then the release 0.3 s later.  The real-socket run is test_manual_and_failsafes.py's."""
    cfg = tmp_path / "qgc.yaml"
    cfg.write_text(yaml.safe_dump({"name": "qgc", "source": "mavlink", "trusted_sysids": [255], "timeout_s": 0.5,
                                   "transfer_slew_us_per_tick": 10.0,
                                   "axes": {"surge": {"axis": 0}, "yaw": {"axis": 3}}, "buttons": {"toggle_mode": 0}}))
    gcs = MemoryGcs()
    stranger = mavlink2.MAVLink(None, srcSystem=77, srcComponent=190)   # another system on the same port
    w = SimWorld(params={"RC_OVERRIDE_TIME": 1}, joystick=load_joystick(cfg), gcs=gcs)
    t_stranger, t_press, t_back, t_again, t_silent = 8.0, 10.0, 14.0, 17.0, 19.0

    def send(mav, x, buttons):
        return lambda: gcs.send(mav.manual_control_encode(1, x, 0, 500, 0, buttons), mav)
    for k in range(10):
        w.at(t_stranger + 0.04 * k, send(stranger, 800, 1))
    back_k, again_k, n = (round((t - t_press) / 0.04) for t in (t_back, t_again, t_silent))
    for k in range(n):   # 25 Hz, each toggle held for 3 frames
        w.at(t_press + 0.04 * k, send(gcs.mav, 600, 1 if k < 3 or back_k <= k < back_k + 3
                                      or again_k <= k < again_k + 3 else 0))
    t_last = t_press + 0.04 * (n - 1)
    w.run(22.0)
    assert not [r for r in w.records if t_stranger <= r.t_s < t_press and r.control == ControlMode.MANUAL]
    manual = w.first(lambda r: r.control == ControlMode.MANUAL, t_press)
    assert manual.t_s - t_press <= TICK_S + 1e-6
    driven = [r.pwm[0] for r in w.records if t_press + 2.0 < r.t_s < t_back and r.pwm is not None]
    assert np.median(driven) > 1600                       # the station's stick drove the thrusters
    auto = w.first(lambda r: r.control == ControlMode.AUTO, t_back)
    assert auto.t_s - t_back <= TICK_S + 1e-6
    i = w.records.index(auto)
    steps = [max(abs(a - b) for a, b in zip(w.records[j].pwm, w.records[j - 1].pwm)) for j in range(i, i + 50)]
    assert max(steps) <= 10.0 + 1e-6                      # bumpless: the transfer's slew bounds every tick
    assert w.first(lambda r: r.control == ControlMode.MANUAL, t_again).t_s - t_again <= TICK_S + 1e-6
    # silent in MANUAL: the sticks' 0.5 s lapse is a fault on the next tick, neutral for 0.3 s, released
    neutral = w.first(lambda r: r.safety == State.NEUTRAL, t_again)
    released = w.first(lambda r: r.safety == State.RELEASED, t_again)
    # (the last frame is read on the tick after it was sent; the lapse counts from there)
    assert 0.5 < neutral.t_s - t_last <= 0.5 + 2 * TICK_S + 1e-6
    assert released.t_s - neutral.t_s == pytest.approx(0.3, abs=1e-6)
    assert any("joystick" in reason or "sticks" in reason for reason in w.app.safety_state.reasons), \
        w.app.safety_state.reasons
