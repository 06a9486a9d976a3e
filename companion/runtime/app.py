"""``companion run``: connect, check, then tick at a fixed rate until the mission ends.

Each tick: drain the link (``telemetry``) -> estimation -> safety -> guidance/control/allocation
(the ``Pipeline``) -> output backend -> a ``TickRecord`` the log writes (``runlog.TickLog``).
On a fault the safety machine holds neutral and then releases the overrides; on exit (mission
end, SIGINT/SIGTERM/SIGHUP, an exception) the same, then the channels are released with the
right values.

This module only wires the pieces: ``telemetry`` (message -> observation), ``preflight``
(parameters -> refusals), ``startup`` (the handshake), ``engage`` (AUTO/MANUAL and the bumpless
transfer), ``scheduler`` (deadlines, overruns), ``runlog`` (the CSV) and ``status`` (the line on
stderr).  Time comes only from the injected ``Clock``.
"""
from __future__ import annotations

import logging
import signal
from pathlib import Path
from types import MappingProxyType
from typing import NamedTuple

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from companion import firmware, manual, monitor, safety
from companion.config.controller import Controller, Profile
from companion.config.mission import Mission
from companion.estimation import EstimatorParams, NavEstimate, update
from companion.pipeline import Pipeline
from companion.runlog import TickLog
from companion.runtime import engage, preflight, status
from companion.runtime.engage import ControlMode
from companion.runtime.link import LINK_READS, AutopilotLink
from companion.runtime.output import BACKENDS, AutopilotParams, OutputConfigError
from companion.runtime.preflight import MAX_OVERRIDE_TIME_S, OVERRIDE_FIX  # noqa: F401 (re-exported)
from companion.runtime.scheduler import LoopStats, Scheduler, wall_period_s
from companion.runtime.startup import (ROVER_MANUAL, STREAMS_HZ, SUB_MANUAL, Handshake,  # noqa: F401
                                       StartupError, manual_mode, wanted_streams)
from companion.runtime.telemetry import MSG_IDS, OBSERVED, TIME_SOURCES, Telemetry  # noqa: F401
from companion.safety import Fault, FaultCode

log = logging.getLogger("companion")

HEARTBEAT_STATE_MAX_AGE_S = 5.0  # the arming state and mode come only with HEARTBEAT
RELEASE_REPEAT_S = 0.3  # vehicle seconds of repeated release frames at the end
TRANSFER_S = engage.TRANSFER_S
POSITION_PROFILES = (Profile.STATION_KEEPING, Profile.WAYPOINTS)


NO_DIAGNOSTICS = MappingProxyType({})


class TickRecord(NamedTuple):
    """What one tick did, for the log and the status line (a named tuple: one per tick, built in
    a fifth of a frozen dataclass's time)."""
    t_s: float
    alive: bool                      # False: the mission ended on this tick (nothing was sent)
    control: ControlMode
    safety: safety.State
    action: safety.Action
    armed: bool
    mode: int
    nav: NavEstimate
    heartbeat_age_s: float
    setpoint: object = None
    pwm: tuple | None = None
    diag: dict = NO_DIAGNOSTICS     # read-only when empty: no dict per tick that has none


class Companion:
    def __init__(self, link: AutopilotLink, clock, vehicle, controller: Controller, mission: Mission,
                 output: str = "rc-override", rate_hz: float | None = None, log_dir: Path | None = None,
                 arm: bool = False, safety_params: safety.SafetyParams | None = None, status_line: bool = False,
                 joystick=None, gcs=None, pilot_channel: int | None = None, pipeline=None,
                 overrun_periods: float | None = None, abort_on_fault: bool = False,
                 set_override_timeout: bool = False, mission_source: str = "yaml"):
        self.link, self.clock, self.vehicle, self.cfg, self.mission = link, clock, vehicle, controller, mission
        self.output_name = output
        self.rate_hz = rate_hz or controller.rate_hz
        self.rate_explicit = rate_hz is not None  # --rate given: refuse rather than run slower
        if not 10.0 <= self.rate_hz <= 200.0:
            raise StartupError(f"--rate {self.rate_hz:g} Hz: allowed 10 .. 200 Hz")
        self.period_s = 1.0 / self.rate_hz
        self.arm = arm
        self.safety_params = safety_params or safety.SafetyParams.from_limits(controller.safety)
        self.pipeline = pipeline if pipeline is not None else Pipeline(vehicle, controller, mission)
        # frozen: built once, not on every tick
        self.estimator_params = EstimatorParams.from_navigation(controller.navigation)
        self.overrun_periods = overrun_periods or controller.safety.overrun_periods
        self.abort_on_fault = abort_on_fault  # step tests: a fault ends the run instead of waiting to resume
        self.set_override_timeout = set_override_timeout  # PARAM_SET RC_OVERRIDE_TIME 1 if longer, checked
        self.frame = vehicle.frame
        self.nav = NavEstimate()
        self.tel = Telemetry()
        self.handshake = Handshake(link, clock, self.tel, self._pump, self._stopped)
        self.backend = None
        self.safety_state = safety.SafetyState()
        self.monitor_params = monitor.MonitorParams.from_controller(controller)
        self.monitor_state = monitor.MonitorState()
        self._monitor_faults: tuple[Fault, ...] = ()
        self.runaway: str | None = None    # a runaway fault ends the run non-zero
        self.stats = LoopStats(wall_period_s(self.period_s, clock))
        self.running = True
        self.stop_reason = ""
        self.status = status.StatusLine(clock) if status_line else None
        self.log_dir = log_dir
        self._log: TickLog | None = None
        self._autopilot_lost = False
        self.resyncs = 0
        # manual override
        self.joystick_cfg = joystick
        self.sticks = None
        self.mavlink_sticks = None
        self.control_mode = ControlMode.AUTO
        self._prev_buttons: frozenset[int] = frozenset()
        self._stick_state = manual.StickState(connected=False)
        self._transfer = engage.Transfer()
        self._last_pwm: tuple[float, ...] | None = None
        self.gcs = gcs
        self.pilot_channels = [pilot_channel] if pilot_channel else []
        self._overrun_fault = False
        self._stream_check_at: float | None = None
        self.gcs_sysid: firmware.GcsSysid | None = None
        self.binding: firmware.OutputBinding | None = None
        self._binding_problems: tuple[str, ...] = ()
        self.stream_results: dict[str, tuple[float, int]] = {}  # name -> (Hz asked last, MAV_RESULT)
        self.attitude_served_hz: float | None = None
        # the ground station's side: telemetry, the autopilot's mission, go-to / speed / pause commands
        from companion.runtime.operator import FROM_AUTOPILOT, Operator
        self.operator = Operator(self, mission_source)
        # the autopilot's messages the companion reads, from the tables next to the code that reads them
        # (telemetry, the link, the operator): only these are decoded, the rest is routed as it came
        self.decoded_messages = OBSERVED | LINK_READS | FROM_AUTOPILOT
        link.decode_only(self.decoded_messages)

    # what the autopilot told us (decoded by ``telemetry``)
    @property
    def params(self) -> dict[str, float]:
        return self.tel.params

    @property
    def armed(self) -> bool:
        return self.tel.armed

    @property
    def custom_mode(self) -> int:
        return self.tel.custom_mode

    @property
    def statustexts(self) -> list[str]:
        return self.tel.statustexts

    # ----- connection -----------------------------------------------------------------------
    def _stopped(self) -> str:
        return "" if self.running else (self.stop_reason or "stopped")

    def _pump(self) -> list:
        msgs = self.link.poll()
        clock, tel, tgt = self.clock, self.tel, self.link.target_system
        for m in msgs:
            if m.get_type() in TIME_SOURCES and m.get_srcComponent() == 1:
                clock.observe(m.time_boot_ms)
            tel.observe(m, clock.now(), tgt)
        self.operator.on_autopilot(msgs)
        if self.gcs is not None:   # every accepted frame, decoded or not, in the order it came
            self.gcs.forward_to_gcs([self.operator.outgoing(m) for m in self.link.frames
                                     if not self.operator.is_for_us(m)])
            for g in self.gcs.poll():
                if self.operator.on_gcs(g):
                    continue  # a command for the companion (or one it flies instead of the autopilot)
                if g.get_type() == "MANUAL_CONTROL":
                    if self.mavlink_sticks is not None:
                        self.mavlink_sticks.observe(g)
                    continue  # the companion is the one who drives: do not pass sticks on
                self.link.write_raw(bytes(g.get_msgbuf()))
        return msgs

    def _watch_streams(self, now: float) -> None:
        """A lost SET_MESSAGE_INTERVAL on a lossy radio, or an autopilot that reset its rates:
        if ATTITUDE comes at less than half the loop rate over 2 s, ask again."""
        if self._stream_check_at is None:
            self._stream_check_at, self.tel.att_count = now + 2.0, 0
            return
        if now >= self._stream_check_at:
            if self.tel.att_count < 0.5 * self.rate_hz * 2.0 and self.link.conn is not None:
                log.info("ATTITUDE at %.1f Hz: requesting streams again", self.tel.att_count / 2.0)
                self.handshake.send_stream_requests(wanted_streams(self.rate_hz))
            self._stream_check_at, self.tel.att_count = now + 2.0, 0

    def _resync(self) -> None:
        """The autopilot came back (rebooted, or the link returned): its stream rates and our
        estimate of its time and position are gone; ask again and start the estimate afresh."""
        self.resyncs += 1
        self.handshake.send_stream_requests(wanted_streams(self.rate_hz))
        self.nav = NavEstimate(origin=self.nav.origin)
        self.tel.clear_observations()
        self._announce("autopilot back: streams requested again")

    def _set_rate(self, hz: float) -> None:
        self.rate_hz = hz
        self.period_s = 1.0 / hz
        self.stats = LoopStats(wall_period_s(self.period_s, self.clock))

    def manual_mode(self) -> int:
        return manual_mode(self.frame)

    def connect(self) -> None:
        hs = self.handshake
        if self.link.conn is None and not self.link.open():
            raise StartupError(f"cannot open {self.link.url} ({self.link.open_error}): is the autopilot (or the "
                               f"SITL) there and the URL right?")
        try:
            hs.wait(lambda: self.link.last_heartbeat is not None or self._bad_signatures() > 20, 15.0,
                    "an autopilot heartbeat")
        except StartupError as exc:
            raise StartupError(self._signing_problem() or str(exc)) from None
        if self._signing_problem():
            raise StartupError(self._signing_problem())
        problem = preflight.frame_problem(self.frame, self.link.last_heartbeat.type, self.vehicle.name)
        if problem:
            raise StartupError(problem)
        required, optional = preflight.param_names()
        hs.read_params(required, optional=optional)
        self.gcs_sysid = firmware.resolve_gcs_sysid(self.params)
        if self.gcs_sysid is not None:
            log.info("autopilot GCS sysid: %s = %d", self.gcs_sysid.param, self.gcs_sysid.value)
        self._bind_outputs()
        if self.binding is not None:
            hs.read_params([f"SERVO{n}_{k}" for n in self.binding.channels for k in ("MIN", "MAX", "TRIM", "REVERSED")])
        # ArduPilot's own override-disable switch (RCx_OPTION 46) is a pilot takeover switch too
        self.pilot_channels += preflight.pilot_switch_channels(self.params)
        self._open_sticks()
        problems = self.preflight_problems()
        if (self.set_override_timeout and preflight.uses_overrides(self.output_name)
                and preflight.only_override_time_wrong(problems)):
            hs.shorten_override_timeout(self.period_s)   # only when nothing else is wrong
            problems = self.preflight_problems()
        if problems:
            raise StartupError("; ".join(problems))
        try:
            self.backend = BACKENDS[self.output_name](self.binding.channels, AutopilotParams(dict(self.params)),
                                                      self.frame)
        except OutputConfigError as exc:
            raise StartupError(str(exc)) from exc
        self.stream_results, follow_hz = hs.request_streams(self.rate_hz, self.rate_explicit)
        if follow_hz is not None:
            self._set_rate(follow_hz)
        hs.wait(lambda: bool(self.tel.att) and (bool(self.tel.gps) or not self.needs_position()), 10.0,
                "attitude and GPS telemetry")
        if self.frame == "boat":
            hs.wait_nav_ready(self.arm)
        self.attitude_served_hz, follow_hz = hs.follow_served_rate(self.rate_hz, self.rate_explicit)
        if follow_hz is not None:
            self._set_rate(follow_hz)
        if self.arm:
            hs.set_manual_and_arm(self.manual_mode())

    def _bind_outputs(self) -> None:
        specs = [firmware.ActuatorSpec(a.name, a.servo_function, a.servo_channel)
                 for a in self.vehicle.actuators]
        functions = {n: int(self.params[f"SERVO{n}_FUNCTION"]) for n in range(1, firmware.SERVO_CHANNELS_READ + 1)
                     if f"SERVO{n}_FUNCTION" in self.params}
        result = firmware.bind_outputs(specs, functions, firmware.OutputPath(self.output_name))
        self.binding, self._binding_problems = result.binding, result.problems
        if self.binding is not None:
            log.info("outputs by function: %s", self.binding.describe([a.name for a in self.vehicle.actuators]))

    def _open_sticks(self) -> None:
        cfg = self.joystick_cfg
        if cfg is None:
            return
        from companion.runtime.joystick import LinuxJoystick, MavlinkManualControl, PygameJoystick
        if cfg.source == "linux":
            self.sticks = LinuxJoystick(cfg.device, self.clock)
        elif cfg.source == "pygame":
            self.sticks = PygameJoystick(self.clock)
        else:
            if self.gcs is None:
                raise StartupError("joystick source 'mavlink' needs a ground-station endpoint (--gcs URL)")
            self.mavlink_sticks = MavlinkManualControl(self.clock, cfg.trusted_sysids)
            self.sticks = self.mavlink_sticks

    def _signing_problem(self) -> str:
        conn = self.link.conn
        if conn is None:
            return ""
        hb = self.link.last_heartbeat
        return preflight.signing_problem(bool(self.link.signing_key), conn.mav.signing.badsig_count, hb is not None,
                                         hb is not None and bool(hb.get_header().incompat_flags & 1))

    def _bad_signatures(self) -> int:
        return self.link.conn.mav.signing.badsig_count if self.link.conn is not None and self.link.signing_key else 0

    def preflight_problems(self) -> list[str]:
        """Why ArduPilot would silently drop what we send (see ``runtime.preflight``)."""
        return preflight.problems(preflight.PreflightInput(self.params, self.output_name, self.link.sysid,
                                                           self.period_s, self._binding_problems))

    def disarm(self) -> None:
        mav, tgt = self.link.mav, self.link.target_system
        self.link.send(mav.command_long_encode(tgt, 1, mavlink2.MAV_CMD_COMPONENT_ARM_DISARM, 0,
                                               0, 0, 0, 0, 0, 0, 0))

    # ----- the loop -------------------------------------------------------------------------
    def needs_position(self) -> bool:
        return self.cfg.profile in POSITION_PROFILES

    def _announce(self, text: str) -> None:
        log.warning("safety: %s", text)
        self.operator.statustext(f"companion: {text}")   # whole, to the autopilot and the ground station

    def _send(self, msgs) -> None:
        for m in msgs:
            self.link.send(m)

    def _manual_inputs(self, now: float) -> tuple[Fault, ...]:
        """Read the sticks, act on buttons; return the faults that manual driving has."""
        cfg = self.joystick_cfg
        if self.sticks is None:
            return ()
        st = self.sticks.poll()
        self._stick_state = st
        ev = manual.button_events(cfg, self._prev_buttons, st.buttons, st.pressed)
        self._prev_buttons = st.buttons
        if ev.toggle_mode:
            self._switch_mode(engage.toggled(self.control_mode))
        if (ev.arm or ev.disarm) and self.link.conn is not None:
            self.link.send(self.link.mav.command_long_encode(self.link.target_system, 1,
                                                             mavlink2.MAV_CMD_COMPONENT_ARM_DISARM, 0,
                                                             1 if ev.arm else 0, 0, 0, 0, 0, 0, 0))
        return engage.manual_faults(cfg, st, self.control_mode, now)

    def _switch_mode(self, mode: ControlMode) -> None:
        if mode == self.control_mode:
            return
        self.control_mode = mode
        if mode == ControlMode.AUTO:  # bumpless: loops start from the current state, outputs slew from the sticks'
            self.pipeline.reset_controllers()
            self._transfer = engage.start_transfer(self.clock.now(), self._last_pwm)
        self._announce(engage.announcement(mode))

    def _slew(self, pwm: tuple[float, ...]) -> tuple[float, ...]:
        step = self.joystick_cfg.transfer_slew_us_per_tick if self.joystick_cfg else engage.DEFAULT_SLEW_US_PER_TICK
        out, self._transfer = engage.slew(self._transfer, self._last_pwm, pwm, step, self.clock.now())
        return out

    def _extra_faults(self) -> tuple[Fault, ...]:
        faults = []
        if self.link.last_heartbeat_s is not None and self.link.heartbeat_age_s() > HEARTBEAT_STATE_MAX_AGE_S:
            faults.append(Fault(FaultCode.HEARTBEAT_STATE_UNKNOWN, f"autopilot mode and arming unknown (no HEARTBEAT "
                                                                   f"for {self.link.heartbeat_age_s():.1f} s)"))
        for ch in self.pilot_channels:
            if self.tel.rc.get(ch, 0) > 1700:
                faults.append(safety.pilot_takeover(f"RC{ch} {self.tel.rc[ch]} us"))
        radius = self.cfg.safety.geofence_radius_m
        if radius > 0 and self.nav.position_stamp_s is not None:
            breach = safety.geofence_breach(self.nav.north_m, self.nav.east_m, radius)
            if breach:
                faults.append(breach)
        if self._overrun_fault:
            faults.append(Fault(FaultCode.OVERRUN, f"tick overrun longer than {self.overrun_periods:g} periods"))
            self._overrun_fault = False
        return tuple(faults) + self._monitor_faults

    def _watch_control(self, now: float, sp) -> None:
        """The monitor's verdict on this tick's control: faults act on the next tick."""
        if not self.pipeline.monitored:
            return
        error, bearing = monitor.errors(self.nav, sp)
        limited = any(self.pipeline.internal.limits.values())   # +1 / -1 where a DOF was limited, else 0
        self.monitor_state, verdict = monitor.watch(
            self.monitor_state, self.monitor_params, now, self.nav.yaw_rate_rad_s, self.nav.surge_m_s,
            sp.surge_m_s if sp is not None else None, error, limited, bearing)
        if verdict.warning:
            self._announce(verdict.warning)
        if verdict.heading_override_rad is not None and sp is not None:
            self.pipeline.turn_into_weather(sp.step_index, verdict.heading_override_rad)
        self._monitor_faults = tuple(Fault(FaultCode.RUNAWAY, f) for f in verdict.faults) if verdict.faults else ()
        if verdict.faults and self.runaway is None:
            self.runaway = "; ".join(verdict.faults)

    def _record(self, now, action, alive=True, sp=None, pwm=None, diag=None) -> TickRecord:
        rec = TickRecord(now, alive, self.control_mode, self.safety_state.state, action, self.armed,
                         self.custom_mode, self.nav, self.link.silence_s(), sp, pwm, diag or NO_DIAGNOSTICS)
        self.operator.after_tick(rec)
        return rec

    def tick(self) -> TickRecord:
        """One control period; the record's ``alive`` is False when the mission is over."""
        now = self.clock.now()
        self.link.heartbeat_if_due()
        self._pump()
        hb_age = self.link.silence_s()
        if hb_age > self.safety_params.heartbeat_timeout_s:
            self._autopilot_lost = True
        elif self._autopilot_lost and self.link.conn is not None:
            self._autopilot_lost = False
            self._resync()
            now = self.clock.now()
        self._watch_streams(now)
        self.nav = update(self.nav, now, self.tel.gps, self.tel.att, self.estimator_params, self.tel.home)
        self.tel.clear_observations()
        manual_faults = self._manual_inputs(now)
        auto = self.control_mode == ControlMode.AUTO
        seen = safety.Observed(self.link.silence_s(), self.nav.attitude_age_s(now),
                               self.nav.position_age_s(now), self.armed, self.custom_mode == self.manual_mode(),
                               gps_fix_ok=self.nav.gps_fix_type >= 3 or not auto)
        faults = safety.assess(self.safety_params, seen, safety.Needs(position=auto and self.needs_position(),
                                                                      attitude=auto),
                               extra=manual_faults + self._extra_faults())
        action, self.safety_state, events = safety.step(self.safety_state, now, faults, self.safety_params)
        for e in events:
            self._announce(e)
        action = self.operator.gate(action, now)   # engaged from the ground (RC switch, command) or not
        sp, pwm, diag = None, None, {}
        mav, tgt = (self.link.mav, self.link.target_system) if self.link.conn is not None else (None, 1)
        if action == safety.COMMAND:
            if auto:
                t_pipe = self.clock.wall()
                sp, pwm, diag = self.pipeline.tick(self.nav, now, self.period_s)
                self.stats.record_pipeline(self.clock.wall() - t_pipe)
                if self.pipeline.progress.done:
                    return self._record(now, action, alive=False, sp=sp, diag=diag)
                pwm = self._slew(pwm)
                self._watch_control(now, sp)
            else:
                pwm = self.pipeline.manual(manual.command(self.joystick_cfg, self._stick_state), self.nav,
                                           self.period_s)
            if mav is not None:
                self._send(self.backend.messages(mav, tgt, pwm))
        elif action == safety.NEUTRAL and mav is not None:
            pwm = self.pipeline.neutral()
            self._send(self.backend.messages(mav, tgt, pwm))
        elif action == safety.RELEASE and mav is not None:
            self._send(self.backend.release(mav, tgt))
            self.pipeline.reset_controllers()
        if pwm is not None:
            self._last_pwm = tuple(pwm)
        return self._record(now, action, sp=sp, pwm=pwm, diag=diag)

    def run(self, max_duration_s: float | None = None) -> dict:
        if self.log_dir is not None:
            self._log = TickLog(self.log_dir, [a.name for a in self.vehicle.actuators])
        clock = self.clock
        sched = Scheduler(clock, self.period_s, self.overrun_periods, self.stats)
        start = sched.start
        try:
            while self.running:
                t_start_wall = clock.wall()
                rec = self.tick()
                work = clock.wall() - t_start_wall
                self.stats.record(t_start_wall, work)
                if not rec.alive:  # the mission ended on this tick: nothing was sent, no row
                    self.stop_reason = "mission complete"
                    break
                if self._log is not None:
                    self._log.write(rec, clock.unix(), work * 1e6)
                if self.status is not None:
                    self.status.show(rec, self.cfg.profile, self.manual_mode())
                if (self.abort_on_fault or self.runaway) and self.safety_state.state == safety.State.RELEASED:
                    self.stop_reason = "aborted: " + "; ".join(self.safety_state.reasons)
                    break
                if max_duration_s is not None and rec.t_s - start > max_duration_s:
                    self.stop_reason = "duration reached"
                    break
                if sched.wait_next():
                    self._overrun_fault = True
        except Exception as exc:
            self.stop_reason = f"exception: {exc!r}"
            raise
        finally:
            self.shutdown(self.stop_reason or "stopped")
        return self.stats.summary()

    def shutdown(self, reason: str) -> None:
        """Neutral, then the release repeated for RELEASE_REPEAT_S (one lost frame must not
        leave a neutral override held for RC_OVERRIDE_TIME), and say why.  ``link.close()``
        then flushes it before a TCP socket closes."""
        clock = self.clock
        if self.link.conn is not None and self.backend is not None:
            self._announce(f"stop: {reason}")
            mav, tgt = self.link.mav, self.link.target_system
            speedup = max(1.0, clock.speedup)
            stages = ((lambda: self.backend.messages(mav, tgt, self.pipeline.neutral()),
                       self.safety_params.neutral_hold_s),
                      (lambda: self.backend.release(mav, tgt), RELEASE_REPEAT_S))
            if not self.operator.engaged:   # out of command (the pilot drives): no neutral, only the release
                stages = stages[1:]
            for frames, hold_s in stages:
                t_end = clock.wall() + hold_s / speedup
                sent = 0
                while clock.wall() < t_end or sent < 3:
                    self._send(frames())
                    sent += 1
                    self._pump()  # keep reading: a full receive queue must not stall the sends
                    clock.sleep(self.period_s / speedup)
        if self._log is not None:
            self._log.close()
            self._log = None
        if self.status is not None:
            self.status.end()


def install_signal_handlers(app: Companion) -> None:
    def stop(signum, frame):
        app.running = False
        app.stop_reason = f"signal {signal.Signals(signum).name}"
    signal.signal(signal.SIGINT, stop)
    signal.signal(signal.SIGTERM, stop)
    signal.signal(signal.SIGHUP, stop)   # the terminal or SSH session closed: release too, do not just die


__all__ = ["Companion", "StartupError", "TickRecord", "install_signal_handlers"]
