"""The companion and the simulated autopilot in one process on simulated time (``sim_world``):
the failsafe, the resync after a lost link and the pilot's takeover with exact latencies, and
the tick's record.  No processes, no sockets, no sleeps: a second job on the machine changes
nothing here.  ``test_manual_and_failsafes.py`` keeps the same scenarios over real sockets as
smoke tests."""
from dataclasses import replace

import pytest

from companion.config.controller import load_controller
from companion.config.mission import parse_mission
from companion.config.vehicle import load_vehicle
from companion.pipeline import Pipeline
from companion.safety import State
from tests.companion.sim_world import SimWorld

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
