"""``companion run``: connect, check, then tick at a fixed rate until the mission ends.

Each tick: drain the link -> estimation -> safety -> guidance/control/allocation (the
``Pipeline``) -> output backend -> logs.  On a fault the safety machine holds neutral and
then releases the overrides; on exit (mission end, SIGINT/SIGTERM/SIGHUP, an exception) the same,
then the channels are released with the right values.
"""
from __future__ import annotations

import csv
import logging
import math
import signal
import sys
import time
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pymavlink import mavutil

from companion import firmware, manual, monitor, safety
from companion.config.controller import Controller
from companion.config.mission import Mission
from companion.estimation import AttitudeObservation, EstimatorParams, GpsObservation, NavEstimate, update
from companion.pipeline import Pipeline
from companion.profiles import LOOPS
from companion.runtime.link import AutopilotLink
from companion.runtime.output import BACKENDS, AutopilotParams, OutputConfigError

log = logging.getLogger("companion")

ROVER_MANUAL, SUB_MANUAL = 0, 19
STREAMS_HZ = {"GPS_RAW_INT": 5.0, "GLOBAL_POSITION_INT": 10.0, "SYS_STATUS": 1.0, "RC_CHANNELS": 10.0,
              "SERVO_OUTPUT_RAW": 10.0, "SYSTEM_TIME": 2.0, "HOME_POSITION": 0.2, "EKF_STATUS_REPORT": 2.0}
MSG_IDS = {"ATTITUDE": 30, "GPS_RAW_INT": 24, "GLOBAL_POSITION_INT": 33, "SYS_STATUS": 1, "RC_CHANNELS": 65,
           "SERVO_OUTPUT_RAW": 36, "SYSTEM_TIME": 2, "HOME_POSITION": 242, "EKF_STATUS_REPORT": 193}
PARAM_ASKS = 4              # PARAM_REQUEST_READs per name before a silent name counts as absent
PARAM_BATCH = 10            # reads in flight at once (ArduPilot queues only a few)
ACK_TIMEOUT_S = 0.5         # wall seconds for one COMMAND_ACK
ACK_TRIES = 5              # a lossy radio loses some commands or their ACKs
NAV_READY_TIMEOUT_S = 120.0  # vehicle seconds: real Rover's EKF takes ~20-40 s after boot to use GPS


MAX_OVERRIDE_TIME_S = 1.0  # the last override may hold this long after the companion dies or its link is cut
OVERRIDE_FIX = f"param set RC_OVERRIDE_TIME {MAX_OVERRIDE_TIME_S:g}"
HEARTBEAT_STATE_MAX_AGE_S = 5.0  # the arming state and mode come only with HEARTBEAT
RELEASE_REPEAT_S = 0.3  # vehicle seconds of repeated release frames at the end
TRANSFER_S = 2.0  # after MANUAL -> AUTO, outputs move at most the configured slew per tick for this long


class StartupError(RuntimeError):
    """The companion refuses to start; the message says why and what to change."""


@dataclass
class LoopStats:
    period_s: float
    ticks: int = 0
    overruns: int = 0
    tick_us: list = field(default_factory=list)
    jitter_us: list = field(default_factory=list)
    _last_start: float | None = None

    def record(self, start_wall: float, work_s: float) -> None:
        self.ticks += 1
        if len(self.tick_us) < 200_000:
            self.tick_us.append(work_s * 1e6)
        if self._last_start is not None:
            self.jitter_us.append(abs((start_wall - self._last_start) - self.period_s) * 1e6)
        self._last_start = start_wall

    def summary(self) -> dict:
        def pct(a, q):
            return float(np.percentile(a, q)) if a else float("nan")
        return {"ticks": self.ticks, "overruns": self.overruns,
                "tick_us": {"median": pct(self.tick_us, 50), "p99": pct(self.tick_us, 99)},
                "period_jitter_us": {"median": pct(self.jitter_us, 50), "p99": pct(self.jitter_us, 99)}}


class Companion:
    def __init__(self, link: AutopilotLink, clock, vehicle, controller: Controller, mission: Mission,
                 output: str = "rc-override", rate_hz: float | None = None, log_dir: Path | None = None,
                 arm: bool = False, safety_params: safety.SafetyParams | None = None, status_line: bool = False,
                 joystick=None, gcs=None, pilot_channel: int | None = None, pipeline=None,
                 overrun_periods: float | None = None, abort_on_fault: bool = False,
                 set_override_timeout: bool = False):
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
        self.overrun_periods = overrun_periods or controller.safety.overrun_periods
        self.abort_on_fault = abort_on_fault  # step tests: a fault ends the run instead of waiting to resume
        self.set_override_timeout = set_override_timeout  # PARAM_SET RC_OVERRIDE_TIME 1 if longer, checked
        self.frame = vehicle.frame
        self.nav = NavEstimate()
        self.params: dict[str, float] = {}
        self.backend = None
        self.safety_state = safety.SafetyState()
        self.monitor_params = monitor.MonitorParams.from_controller(controller)
        self.monitor_state = monitor.MonitorState()
        self._monitor_faults: tuple[str, ...] = ()
        self.runaway: str | None = None    # a runaway fault ends the run non-zero
        self.stats = LoopStats(self.period_s / max(1e-9, getattr(clock, 'speedup', 1.0)))  # wall period
        self.running = True
        self.stop_reason = ""
        self.status_line = status_line
        self.log_dir = log_dir
        self._csv = None
        self._gps: list[GpsObservation] = []
        self._att: list[AttitudeObservation] = []
        self._home: tuple[float, float] | None = None
        self.armed = False
        self.custom_mode = -1
        self.statustexts: list[str] = []
        self._last_status = 0.0
        self._autopilot_lost = False
        self.resyncs = 0
        # manual override
        self.joystick_cfg = joystick
        self.sticks = None
        self.mavlink_sticks = None
        self.control_mode = "AUTO"
        self._prev_buttons: frozenset[int] = frozenset()
        self._stick_state = manual.StickState(connected=False)
        self._transfer = False
        self._transfer_until = 0.0
        self._last_pwm: tuple[float, ...] | None = None
        self.gcs = gcs
        self.pilot_channels = [pilot_channel] if pilot_channel else []
        self._rc: dict[int, int] = {}
        self._overrun_fault = False
        self._att_count = 0
        self._stream_check_at: float | None = None
        self.gcs_sysid: firmware.GcsSysid | None = None
        self.binding: firmware.OutputBinding | None = None
        self._binding_problems: tuple[str, ...] = ()
        self.stream_results: dict[str, tuple[float, int]] = {}  # name -> (Hz asked last, MAV_RESULT)
        self.attitude_served_hz: float | None = None
        self.ekf_flags: int | None = None
        self.prearm_ok: bool | None = None
        self._acks: deque = deque(maxlen=32)  # COMMAND_ACKs, read while waiting for one (bounded: the
        # servo backend's DO_SET_SERVO gets one per actuator per tick)
        self._last_fix: int | None = None
        self._att_boot_ms: list[int] | None = None  # collected only while measuring the served rate

    # ----- connection -----------------------------------------------------------------------
    def _pump(self) -> list:
        msgs = self.link.poll()
        for m in msgs:
            self._observe(m)
        if self.gcs is not None:
            self.gcs.forward_to_gcs(msgs)
            for g in self.gcs.poll():
                if g.get_type() == "MANUAL_CONTROL":
                    if self.mavlink_sticks is not None:
                        self.mavlink_sticks.observe(g)
                    continue  # the companion is the one who drives: do not pass sticks on
                self.link.write_raw(bytes(g.get_msgbuf()))
        return msgs

    def _observe(self, m) -> None:
        t = m.get_type()
        now = self.clock.now()
        if t in ("ATTITUDE", "SYSTEM_TIME", "GLOBAL_POSITION_INT") and m.get_srcComponent() == 1:
            self.clock.observe(m.time_boot_ms)
            now = self.clock.now()
        if t == "ATTITUDE":
            self._att.append(AttitudeObservation(now, m.roll, m.yaw, m.rollspeed, m.yawspeed))
            self._att_count += 1
            if self._att_boot_ms is not None:
                self._att_boot_ms.append(m.time_boot_ms)
        elif t == "GPS_RAW_INT":
            self._gps.append(GpsObservation(now, m.lat * 1e-7, m.lon * 1e-7, m.vel / 100.0, m.cog / 100.0,
                                            m.fix_type, max(0.1, m.eph / 100.0) if m.eph != 65535 else 1.0))
        elif t == "HOME_POSITION" and self._home is None:
            self._home = (m.latitude * 1e-7, m.longitude * 1e-7)
        elif t == "HEARTBEAT" and m.get_srcComponent() == 1 and m.get_srcSystem() == self.link.target_system:
            self.armed = bool(m.base_mode & mavutil.mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
            self.custom_mode = m.custom_mode
        elif t == "PARAM_VALUE":
            self.params[m.param_id] = float(m.param_value)
        elif t == "STATUSTEXT":
            self.statustexts.append(m.text)
        elif t == "COMMAND_ACK":
            self._acks.append(m)
        elif t == "EKF_STATUS_REPORT" and m.get_srcComponent() == 1:
            self.ekf_flags = int(m.flags)
        elif t == "SYS_STATUS" and m.get_srcComponent() == 1:
            if m.onboard_control_sensors_present & firmware.MAV_SYS_STATUS_PREARM_CHECK:
                self.prearm_ok = bool(m.onboard_control_sensors_health & firmware.MAV_SYS_STATUS_PREARM_CHECK)
        elif t == "RC_CHANNELS":
            self._rc = {i: getattr(m, f"chan{i}_raw") for i in range(1, 19)}

    def _wait(self, predicate, timeout_s: float, what: str) -> None:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if not self.running:  # SIGINT/SIGTERM while starting: stop before anything is armed
                raise StartupError(f"stopped ({self.stop_reason}) while waiting for {what}")
            self.link.heartbeat_if_due()
            self._pump()
            if predicate():
                return
            time.sleep(0.005)
        raise StartupError(f"timed out after {timeout_s:g} s waiting for {what}")

    def _read_params(self, names: list[str], optional: tuple[str, ...] = (), timeout_s: float = 15.0) -> None:
        """PARAM_REQUEST_READ by name, a few in flight at a time, each asked up to PARAM_ASKS
        times.  ArduPilot stays silent for a name it does not have, so an ``optional`` name
        that never answers is simply absent; a required one is refused with the right words."""
        mav, tgt = self.link.mav, self.link.target_system
        wanted = list(dict.fromkeys(list(names) + list(optional)))
        asks = {n: 0 for n in wanted}
        answered_before = len(self.params)
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            pending = [n for n in wanted if n not in self.params and asks[n] < PARAM_ASKS]
            if not pending:
                break
            batch = sorted(pending, key=lambda n: asks[n])[:PARAM_BATCH]
            for n in batch:
                self.link.send(mav.param_request_read_encode(tgt, 1, n.encode(), -1))
                asks[n] += 1
            t_batch = time.monotonic() + 0.25
            while time.monotonic() < t_batch and not all(n in self.params for n in batch):
                self.link.heartbeat_if_due()
                self._pump()
                time.sleep(0.003)
        t_late = time.monotonic() + 0.3  # the last replies of a slow link
        while time.monotonic() < t_late and any(n not in self.params for n in names):
            self._pump()
            time.sleep(0.005)
        missing = [n for n in names if n not in self.params]
        if missing:
            answered_any = len(self.params) > answered_before or any(n in self.params for n in wanted)
            raise StartupError(firmware.missing_params_message(missing, answered_any, PARAM_ASKS))

    def _wanted_streams(self) -> dict[str, float]:
        return dict(STREAMS_HZ, ATTITUDE=self.rate_hz)   # attitude at the loop's rate, the rest slower

    def _send_stream_requests(self, wanted: dict[str, float]) -> None:
        mav, tgt = self.link.mav, self.link.target_system
        for name, hz in wanted.items():
            self.link.send(mav.command_long_encode(tgt, 1, mavutil.mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, 0,
                                                   MSG_IDS[name], 1e6 / hz, 0, 0, 0, 0, 0))

    def _watch_streams(self, now: float) -> None:
        """A lost SET_MESSAGE_INTERVAL on a lossy radio, or an autopilot that reset its rates:
        if ATTITUDE comes at less than half the loop rate over 2 s, ask again."""
        if self._stream_check_at is None:
            self._stream_check_at, self._att_count = now + 2.0, 0
            return
        if now >= self._stream_check_at:
            if self._att_count < 0.5 * self.rate_hz * 2.0 and self.link.conn is not None:
                log.info("ATTITUDE at %.1f Hz: requesting streams again", self._att_count / 2.0)
                self._send_stream_requests(self._wanted_streams())
            self._stream_check_at, self._att_count = now + 2.0, 0

    def _resync(self) -> None:
        """The autopilot came back (rebooted, or the link returned): its stream rates and our
        estimate of its time and position are gone; ask again and start the estimate afresh."""
        self.resyncs += 1
        self._send_stream_requests(self._wanted_streams())
        self.nav = NavEstimate(origin=self.nav.origin)
        self._gps.clear()
        self._att.clear()
        self._announce("autopilot back: streams requested again")

    def _interval_command(self, name: str, hz: float) -> int | None:
        """One SET_MESSAGE_INTERVAL and its COMMAND_ACK (ArduPilot's ACK does not name the
        message, so one at a time); the MAV_RESULT, or None when no ACK came."""
        mav, tgt = self.link.mav, self.link.target_system
        for _ in range(ACK_TRIES):
            self._acks.clear()
            self.link.send(mav.command_long_encode(tgt, 1, mavutil.mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, 0,
                                                   MSG_IDS[name], 1e6 / hz, 0, 0, 0, 0, 0))
            deadline = time.monotonic() + ACK_TIMEOUT_S
            while time.monotonic() < deadline:
                self.link.heartbeat_if_due()
                self._pump()
                for a in self._acks:
                    # ours only: with --gcs a ground station's own requests are answered on this link too
                    if (a.command == mavutil.mavlink.MAV_CMD_SET_MESSAGE_INTERVAL
                            and getattr(a, "target_system", 0) in (0, self.link.sysid)
                            and getattr(a, "target_component", 0) in (0, self.link.compid)):
                        return int(a.result)
                time.sleep(0.002)
        return None

    def _request_streams(self) -> None:
        """Each stream's ACK checked; ATTITUDE falls back to the fastest rate accepted and the
        loop follows it (or refuses with the fix, see ``firmware.decide_loop_rate``)."""
        mav, tgt = self.link.mav, self.link.target_system
        accepted_att: float | None = None
        att_unanswered = False
        for hz in firmware.rate_candidates_hz(self.rate_hz):
            result = self._interval_command("ATTITUDE", hz)
            self.stream_results["ATTITUDE"] = (hz, -1 if result is None else result)
            if result == mavutil.mavlink.MAV_RESULT_ACCEPTED:
                accepted_att = hz
                break
            denied = [t for t in self.statustexts[-4:] if "too fast" in t or "SCHED_LOOP_RATE" in t]
            log.warning("ATTITUDE at %g Hz: %s%s", hz, "no COMMAND_ACK" if result is None else f"MAV_RESULT {result}",
                        f" ({' '.join(denied)})" if denied else "")
            att_unanswered = result is None
            if result != mavutil.mavlink.MAV_RESULT_DENIED:
                break  # no answer, or not a rate problem: slower will not help
        for name, hz in STREAMS_HZ.items():
            result = self._interval_command(name, hz)
            self.stream_results[name] = (hz, -1 if result is None else result)
        served = ", ".join(f"{n} {hz:g} Hz {'ok' if r == 0 else ('no ACK' if r < 0 else f'result {r}')}"
                           for n, (hz, r) in self.stream_results.items())
        log.info("streams: %s", served)
        if not any(r == 0 for _, r in self.stream_results.values()):  # an older autopilot: the stream groups
            log.warning("SET_MESSAGE_INTERVAL not accepted; falling back to REQUEST_DATA_STREAM")
            for stream, hz in ((mavutil.mavlink.MAV_DATA_STREAM_EXTRA1, self.rate_hz),
                               (mavutil.mavlink.MAV_DATA_STREAM_EXTENDED_STATUS, 5),
                               (mavutil.mavlink.MAV_DATA_STREAM_POSITION, 10),
                               (mavutil.mavlink.MAV_DATA_STREAM_RC_CHANNELS, 10)):
                self.link.send(mav.request_data_stream_encode(tgt, 1, stream, int(hz), 1))
            return
        if att_unanswered:  # every try or its ACK lost: keep the rate; the served rate is measured below
            log.warning("ATTITUDE at %g Hz: no COMMAND_ACK after %d tries; keeping the loop rate", self.rate_hz,
                        ACK_TRIES)
            return
        decision = firmware.decide_loop_rate(self.rate_hz, accepted_att, self.rate_explicit)
        if decision.outcome is firmware.RateOutcome.REFUSED:
            raise StartupError(decision.message)
        if decision.outcome is firmware.RateOutcome.FOLLOWED:
            log.warning("%s", decision.message)
            self._set_rate(decision.loop_hz)
        else:
            log.info("%s", decision.message)

    def _set_rate(self, hz: float) -> None:
        self.rate_hz = hz
        self.period_s = 1.0 / hz
        self.stats = LoopStats(self.period_s / max(1e-9, getattr(self.clock, 'speedup', 1.0)))

    def _follow_served_rate(self) -> None:
        """What arrives, measured on the autopilot's clock (twice when short, so one slow second at
        boot does not count); the loop follows it down the ladder, or refuses an explicit --rate."""
        served = self._measure_attitude_rate()
        if served < firmware.SERVED_FRACTION * self.rate_hz:
            served = max(served, self._measure_attitude_rate(2.0))
        self.attitude_served_hz = served
        log.info("ATTITUDE served at %.1f Hz (loop %g Hz)", served, self.rate_hz)
        decision = firmware.decide_served_rate(self.rate_hz, served, self.rate_explicit)
        if decision.outcome is firmware.RateOutcome.REFUSED:
            raise StartupError(decision.message)
        if decision.outcome is firmware.RateOutcome.FOLLOWED:
            log.warning("%s", decision.message)
            self._interval_command("ATTITUDE", decision.loop_hz)  # evenly paced at the rate we run
            self._set_rate(decision.loop_hz)

    def _measure_attitude_rate(self, span_s: float = 1.0) -> float:
        """ATTITUDE per second of the autopilot's own time (time_boot_ms, so TCP bursts and a
        sped-up SITL do not count) over ``span_s``: what is served, not what was accepted."""
        self._att_boot_ms = []
        wall_end = time.monotonic() + span_s / max(1.0, self.clock.speedup) + 3.0
        try:
            while time.monotonic() < wall_end:
                self.link.heartbeat_if_due()
                self._pump()
                b = self._att_boot_ms
                if len(b) >= 2 and b[-1] - b[0] >= span_s * 1000.0:
                    break
                time.sleep(0.002)
            b = self._att_boot_ms
            return (len(b) - 1) / ((b[-1] - b[0]) / 1000.0) if len(b) >= 2 and b[-1] > b[0] else 0.0
        finally:
            self._att_boot_ms = None
            self._att.clear()

    def manual_mode(self) -> int:
        return SUB_MANUAL if self.frame == "sub" else ROVER_MANUAL

    def connect(self) -> None:
        if self.link.conn is None and not self.link.open():
            raise StartupError(f"cannot open {self.link.url} ({self.link.open_error}): is the autopilot (or the "
                               f"SITL) there and the URL right?")
        try:
            self._wait(lambda: self.link.last_heartbeat is not None or self._bad_signatures() > 20, 15.0,
                       "an autopilot heartbeat")
        except StartupError as exc:
            raise StartupError(self._signing_problem() or str(exc)) from None
        if self._signing_problem():
            raise StartupError(self._signing_problem())
        if self._frame_problem():
            raise StartupError(self._frame_problem())
        servo_fn = [f"SERVO{n}_FUNCTION" for n in range(1, firmware.SERVO_CHANNELS_READ + 1)]
        optional = firmware.GCS_SYSID_PARAMS + ("RC_OPTIONS", "RCMAP_ROLL", "RCMAP_THROTTLE")
        optional += tuple(f"RC{c}_{k}" for c in range(1, 9) for k in ("MIN", "MAX", "TRIM", "DZ"))
        optional += tuple(f"RC{c}_OPTION" for c in range(1, 17))
        self._read_params(["RC_OVERRIDE_TIME"] + servo_fn, optional=optional)
        self.gcs_sysid = firmware.resolve_gcs_sysid(self.params)
        if self.gcs_sysid is not None:
            log.info("autopilot GCS sysid: %s = %d", self.gcs_sysid.param, self.gcs_sysid.value)
        self._bind_outputs()
        if self.binding is not None:
            self._read_params([f"SERVO{n}_{k}" for n in self.binding.channels for k in ("MIN", "MAX", "TRIM", "REVERSED")])
        # ArduPilot's own override-disable switch (RCx_OPTION 46) is a pilot takeover switch too
        self.pilot_channels += [c for c in range(1, 17) if int(self.params.get(f"RC{c}_OPTION", 0)) == 46]
        self._open_sticks()
        problems = self.preflight_problems()
        if self.set_override_timeout and self._uses_overrides() and all(OVERRIDE_FIX in p for p in problems):
            self._shorten_override_timeout()   # only when nothing else is wrong: a refusal changes nothing
            problems = self.preflight_problems()
        if problems:
            raise StartupError("; ".join(problems))
        try:
            self.backend = BACKENDS[self.output_name](self.binding.channels, AutopilotParams(dict(self.params)),
                                                      self.frame)
        except OutputConfigError as exc:
            raise StartupError(str(exc)) from exc
        self._request_streams()
        self._wait(lambda: bool(self._att) and (bool(self._gps) or not self.needs_position()), 10.0,
                   "attitude and GPS telemetry")
        if self.frame == "boat":
            self._wait_nav_ready()
        self._follow_served_rate()
        if self.arm:
            self._arm()

    def _bind_outputs(self) -> None:
        specs = [firmware.ActuatorSpec(a.name, a.servo_function, a.servo_channel)
                 for a in self.vehicle.actuators]
        functions = {n: int(self.params[f"SERVO{n}_FUNCTION"]) for n in range(1, firmware.SERVO_CHANNELS_READ + 1)
                     if f"SERVO{n}_FUNCTION" in self.params}
        result = firmware.bind_outputs(specs, functions, firmware.OutputPath(self.output_name))
        self.binding, self._binding_problems = result.binding, result.problems
        if self.binding is not None:
            log.info("outputs by function: %s", self.binding.describe([a.name for a in self.vehicle.actuators]))

    def _wait_nav_ready(self) -> None:
        """A mission starts only once the autopilot's EKF uses GPS (and its pre-arm checks pass
        when we are to arm): until then real Rover's position is junk and it refuses GUIDED."""
        t0 = self.clock.now()
        wall_end = time.monotonic() + NAV_READY_TIMEOUT_S / max(1.0, self.clock.speedup) + 10.0
        last_note = -1.0
        while True:
            self.link.heartbeat_if_due()
            for m in self._pump():
                if m.get_type() == "GPS_RAW_INT":
                    self._last_fix = m.fix_type
            r = firmware.NavReadiness(self.ekf_flags, self._last_fix,
                                      None if (self.armed or not self.arm) else self.prearm_ok)
            reasons = firmware.not_ready_reasons(r)
            waited = self.clock.now() - t0
            if not reasons:
                if waited > 0.5:
                    log.warning("navigation ready after %.1f s (EKF flags %s)", waited,
                                "n/a" if self.ekf_flags is None else f"0x{self.ekf_flags:x}")
                return
            if waited - last_note >= 5.0:
                last_note = waited
                log.warning("waiting for the autopilot's navigation: %s", "; ".join(reasons))
            if waited > NAV_READY_TIMEOUT_S or time.monotonic() > wall_end:
                texts = "; ".join(self.statustexts[-3:])
                raise StartupError(f"navigation not ready after {waited:.0f} s: {'; '.join(reasons)}"
                                   + (f" (autopilot: {texts})" if texts else "")
                                   + "; check the GPS antenna and wait for a 3D fix before starting")
            time.sleep(0.01)
            self._gps.clear()
            self._att.clear()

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
        """MAVLink 2 signing that does not match: a wrong key (the autopilot's frames fail the
        check, none gets through) or no key against an autopilot that signs (it drops ours)."""
        conn = self.link.conn
        if conn is None:
            return ""
        if self.link.signing_key and conn.mav.signing.badsig_count > 0 and self.link.last_heartbeat is None:
            return (f"the autopilot's frames fail the MAVLink 2 signing check ({conn.mav.signing.badsig_count} "
                    f"with a bad signature): the --signing-key file does not hold the autopilot's signing "
                    f"passphrase; give the file it was set up with")
        hb = self.link.last_heartbeat
        if not self.link.signing_key and hb is not None and hb.get_header().incompat_flags & 1:
            return ("the autopilot uses MAVLink 2 signing and drops unsigned commands: run with --signing-key FILE "
                    "(the file holding its signing passphrase)")
        return ""

    def _frame_problem(self) -> str:
        """The vehicle file's frame against the autopilot's HEARTBEAT type: a boat file needs Rover
        with the boat frame (MAV_TYPE 11), a sub file ArduSub (12)."""
        want = {"boat": mavutil.mavlink.MAV_TYPE_SURFACE_BOAT, "sub": mavutil.mavlink.MAV_TYPE_SUBMARINE}[self.frame]
        got = self.link.last_heartbeat.type
        if got == want:
            return ""
        if self.frame == "boat" and got == mavutil.mavlink.MAV_TYPE_GROUND_ROVER:
            return ("the autopilot is a ground rover (HEARTBEAT type 10) but the vehicle file is a boat: set "
                    "FRAME_CLASS 2 (boat) on the autopilot and reboot it")
        names = {mavutil.mavlink.MAV_TYPE_SURFACE_BOAT: "a Rover boat (type 11)",
                 mavutil.mavlink.MAV_TYPE_SUBMARINE: "ArduSub (type 12)"}
        return (f"the vehicle file {self.vehicle.name} is for {names[want]} but the autopilot is "
                f"{names.get(got, f'HEARTBEAT type {got}')}: give the vehicle file of this vehicle")

    def _bad_signatures(self) -> int:
        return self.link.conn.mav.signing.badsig_count if self.link.conn is not None and self.link.signing_key else 0

    def _uses_overrides(self) -> bool:
        return self.output_name in ("rc-override", "rc-passthrough", "manual-control")

    def _shorten_override_timeout(self) -> None:
        """--set-override-timeout: PARAM_SET RC_OVERRIDE_TIME to the safe value when it is longer,
        never lapses, is 0 (overrides off) or shorter than three periods, and believe it only from
        the autopilot's PARAM_VALUE echo."""
        ot = self.params.get("RC_OVERRIDE_TIME", 3.0)
        if 3 * self.period_s <= ot <= MAX_OVERRIDE_TIME_S:
            return
        mav, tgt = self.link.mav, self.link.target_system
        self.params.pop("RC_OVERRIDE_TIME", None)
        for _ in range(5):
            self.link.send(mav.param_set_encode(tgt, 1, b"RC_OVERRIDE_TIME", MAX_OVERRIDE_TIME_S,
                                                mavutil.mavlink.MAV_PARAM_TYPE_REAL32))
            try:
                self._wait(lambda: "RC_OVERRIDE_TIME" in self.params, 1.0, "the RC_OVERRIDE_TIME echo")
            except StartupError:
                if not self.running:
                    raise
                continue
            if abs(self.params["RC_OVERRIDE_TIME"] - MAX_OVERRIDE_TIME_S) < 1e-3:
                log.warning("set RC_OVERRIDE_TIME %g s (was %g s)", MAX_OVERRIDE_TIME_S, ot)
                return
            break
        got = self.params.get("RC_OVERRIDE_TIME")
        raise StartupError(f"the autopilot did not take RC_OVERRIDE_TIME {MAX_OVERRIDE_TIME_S:g} (it answered "
                           f"{'nothing' if got is None else f'{got:g}'}); set it on the autopilot: {OVERRIDE_FIX}")

    def preflight_problems(self) -> list[str]:
        """Why ArduPilot would silently drop what we send (REFERENCE.md section 1), outputs the
        vehicle file names that the autopilot does not drive, or an autopilot that would keep
        driving on our last command for long after we are gone."""
        problems = list(self._binding_problems)
        if self._uses_overrides():
            g = self.gcs_sysid
            if g is None:
                problems.append(f"the autopilot has neither {' nor '.join(firmware.GCS_SYSID_PARAMS)}: cannot tell "
                                "whose overrides it accepts")
            elif g.value != self.link.sysid:
                problems.append(f"autopilot {g.param} is {g.value} but the companion sends as sysid {self.link.sysid}: "
                                f"its overrides would be dropped; set {g.param}={self.link.sysid} or run with "
                                f"--sysid {g.value}")
            ot = self.params.get("RC_OVERRIDE_TIME", 3.0)
            if ot == 0:
                problems.append(f"autopilot RC_OVERRIDE_TIME is 0: overrides are disabled; fix: {OVERRIDE_FIX}")
            elif 0 < ot < 3 * self.period_s:
                problems.append(f"RC_OVERRIDE_TIME {ot:g} s is shorter than three control periods; fix: {OVERRIDE_FIX}")
            elif ot < 0 or ot > MAX_OVERRIDE_TIME_S:
                lasts = "forever" if ot < 0 else f"for {ot:g} s"
                problems.append(f"autopilot RC_OVERRIDE_TIME is {ot:g} s: if the companion dies or its link is cut "
                                f"the boat keeps its last command {lasts}; fix: {OVERRIDE_FIX} (or start with "
                                f"--set-override-timeout)")
            if int(self.params.get("RC_OPTIONS", 0)) & 2:
                problems.append("autopilot RC_OPTIONS bit 1 is set: it ignores MAVLink overrides")
        return problems

    def _arm(self) -> None:
        mav, tgt = self.link.mav, self.link.target_system
        mode = self.manual_mode()
        self._wait_command(lambda: mav.command_long_encode(tgt, 1, mavutil.mavlink.MAV_CMD_DO_SET_MODE, 0,
                                                           mavutil.mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, mode,
                                                           0, 0, 0, 0, 0),
                           lambda: self.custom_mode == mode, "MANUAL mode")
        self._wait_command(lambda: mav.command_long_encode(tgt, 1, mavutil.mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0,
                                                           1, 0, 0, 0, 0, 0, 0),
                           lambda: self.armed, "arming")

    def _wait_command(self, build, done, what: str, tries: int = 10) -> None:
        for _ in range(tries):
            self.link.send(build())
            try:
                self._wait(done, 1.0, what)
                return
            except StartupError:
                if not self.running:
                    raise
                continue
        texts = "; ".join(self.statustexts[-3:])
        raise StartupError(f"the autopilot refused {what}" + (f" ({texts})" if texts else ""))

    def disarm(self) -> None:
        mav, tgt = self.link.mav, self.link.target_system
        self.link.send(mav.command_long_encode(tgt, 1, mavutil.mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0,
                                               0, 0, 0, 0, 0, 0, 0))

    # ----- the loop -------------------------------------------------------------------------
    def needs_position(self) -> bool:
        return self.cfg.profile in ("station-keeping", "waypoints")

    def _announce(self, text: str) -> None:
        log.warning("safety: %s", text)
        self.link.statustext(f"companion: {text}"[:50])

    def _open_log(self) -> None:
        if self.log_dir is None:
            return
        self.log_dir.mkdir(parents=True, exist_ok=True)
        f = open(self.log_dir / "companion.csv", "w", newline="", buffering=1)  # line-buffered: readable live
        diag_cols = [f"{l}_{k}" for l in LOOPS for k in ("s", "sigma", "eq", "sw", "sp")] + ["heading_sp"]
        self._csv_cols = (["t_s", "wall_s", "control", "step", "safety", "armed", "mode", "north_m", "east_m", "heading_rad", "roll_rad",
                           "surge_m_s", "sway_m_s", "yaw_rate_rad_s", "roll_rate_rad_s", "sp_surge_m_s",
                           "sp_heading_rad", "sp_roll_rate_rad_s", "sp_hold_north_m", "sp_hold_east_m",
                           "attitude_age_s", "position_age_s", "heartbeat_age_s"]
                          + diag_cols + [f"pwm_{a.name}" for a in self.vehicle.actuators] + ["tick_us"])
        self._csv_file = f
        self._csv = csv.writer(f)
        self._csv.writerow(self._csv_cols)

    def _log_row(self, now, sp, pwm, diag, tick_us) -> None:
        if self._csv is None:
            return
        nav = self.nav
        row = {"t_s": now, "wall_s": time.time(), "control": self.control_mode,
               "step": sp.step_name if sp else "", "safety": self.safety_state.state,
               "armed": int(self.armed), "mode": self.custom_mode, "north_m": nav.north_m, "east_m": nav.east_m,
               "heading_rad": nav.heading_rad, "roll_rad": nav.roll_rad, "surge_m_s": nav.surge_m_s,
               "sway_m_s": nav.sway_m_s, "yaw_rate_rad_s": nav.yaw_rate_rad_s, "roll_rate_rad_s": nav.roll_rate_rad_s,
               "attitude_age_s": nav.attitude_age_s(now), "position_age_s": nav.position_age_s(now),
               "heartbeat_age_s": self.link.heartbeat_age_s(), "tick_us": tick_us}
        if sp is not None:
            row.update(sp_surge_m_s=sp.surge_m_s, sp_heading_rad=sp.heading_rad, sp_roll_rate_rad_s=sp.roll_rate_rad_s,
                       sp_hold_north_m=sp.hold_north_m, sp_hold_east_m=sp.hold_east_m)
        row.update(diag)
        for a, p in zip(self.vehicle.actuators, pwm or ()):
            row[f"pwm_{a.name}"] = p
        self._csv.writerow(["" if row.get(c) is None else (
            (f"{row[c]:.6f}" if c == "wall_s" else f"{row[c]:.6g}") if isinstance(row[c], float) else row[c])
            for c in self._csv_cols])

    def _send(self, msgs) -> None:
        for m in msgs:
            self.link.send(m)

    def _manual_inputs(self, now: float) -> tuple[str, ...]:
        """Read the sticks, act on buttons; return the faults that manual driving has."""
        cfg = self.joystick_cfg
        if self.sticks is None:
            return ()
        st = self.sticks.poll()
        self._stick_state = st
        ev = manual.button_events(cfg, self._prev_buttons, st.buttons, st.pressed)
        self._prev_buttons = st.buttons
        if ev.toggle_mode:
            self._switch_mode("MANUAL" if self.control_mode == "AUTO" else "AUTO")
        if (ev.arm or ev.disarm) and self.link.conn is not None:
            self.link.send(self.link.mav.command_long_encode(self.link.target_system, 1,
                                                             mavutil.mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0,
                                                             1 if ev.arm else 0, 0, 0, 0, 0, 0, 0))
        if self.control_mode != "MANUAL":
            return ()
        if not manual.stick_fresh(cfg, st, now):
            return ("joystick lost",)
        if not manual.deadman_held(cfg, st):
            return ("dead-man button released",)
        return ()

    def _switch_mode(self, mode: str) -> None:
        if mode == self.control_mode:
            return
        self.control_mode = mode
        if mode == "AUTO":  # bumpless: loops start from the current state, outputs slew from the sticks'
            self.pipeline.reset_controllers()
            self._transfer = self._last_pwm is not None
            self._transfer_until = self.clock.now() + TRANSFER_S
        self._announce(f"{mode}" + (": pilot's sticks" if mode == "MANUAL" else ": controllers from the current state"))

    def _slew(self, pwm: tuple[float, ...]) -> tuple[float, ...]:
        if not self._transfer or self._last_pwm is None:
            return pwm
        step = self.joystick_cfg.transfer_slew_us_per_tick if self.joystick_cfg else 10.0
        out = tuple(p0 + max(-step, min(step, p - p0)) for p0, p in zip(self._last_pwm, pwm))
        if self.clock.now() >= self._transfer_until and all(abs(a - b) < 1e-6 for a, b in zip(out, pwm)):
            self._transfer = False
        return out

    def _extra_faults(self) -> tuple[str, ...]:
        faults = []
        if self.link.last_beat_s is not None and self.link.beat_age_s() > HEARTBEAT_STATE_MAX_AGE_S:
            faults.append(f"autopilot mode and arming unknown (no HEARTBEAT for {self.link.beat_age_s():.1f} s)")
        for ch in self.pilot_channels:
            if self._rc.get(ch, 0) > 1700:
                faults.append(f"{safety.PILOT} (RC{ch} {self._rc[ch]} us)")
        radius = self.cfg.safety.geofence_radius_m
        if radius > 0 and self.nav.position_stamp_s is not None:
            breach = safety.geofence_breach(self.nav.north_m, self.nav.east_m, radius)
            if breach:
                faults.append(breach)
        if self._overrun_fault:
            faults.append(f"tick overrun longer than {self.overrun_periods:g} periods")
            self._overrun_fault = False
        return tuple(faults) + self._monitor_faults

    def _watch_control(self, now: float, sp) -> None:
        """The monitor's verdict on this tick's control: faults act on the next tick."""
        if not self.pipeline.monitored:
            return
        error, bearing = monitor.errors(self.nav, sp)
        limited = any(v != 0 for v in self.pipeline.internal.limits.values())
        self.monitor_state, verdict = monitor.watch(
            self.monitor_state, self.monitor_params, now, self.nav.yaw_rate_rad_s, self.nav.surge_m_s,
            sp.surge_m_s if sp is not None else None, error, limited, bearing)
        if verdict.warning:
            self._announce(verdict.warning)
        if verdict.heading_override_rad is not None and sp is not None:
            self.pipeline.turn_into_weather(sp.step_index, verdict.heading_override_rad)
        self._monitor_faults = verdict.faults
        if verdict.faults and self.runaway is None:
            self.runaway = "; ".join(verdict.faults)

    def tick(self) -> bool:
        """One control period; False when the mission is over."""
        now = self.clock.now()
        self.link.heartbeat_if_due()
        self._pump()
        hb_age = self.link.heartbeat_age_s()
        if hb_age > self.safety_params.heartbeat_timeout_s:
            self._autopilot_lost = True
        elif self._autopilot_lost and self.link.conn is not None:
            self._autopilot_lost = False
            self._resync()
            now = self.clock.now()
        self._watch_streams(now)
        origin = self._home
        self.nav = update(self.nav, now, self._gps, self._att, EstimatorParams(), origin)
        self._gps.clear()
        self._att.clear()
        manual_faults = self._manual_inputs(now)
        auto = self.control_mode == "AUTO"
        faults = safety.assess(now, self.safety_params, self.link.heartbeat_age_s(), self.nav.attitude_age_s(now),
                               self.nav.position_age_s(now), auto and self.needs_position(), self.armed,
                               self.custom_mode == self.manual_mode(), self.nav.gps_fix_type >= 3 or not auto,
                               extra=manual_faults + self._extra_faults(), needs_attitude=auto)
        action, self.safety_state, events = safety.step(self.safety_state, now, faults, self.safety_params)
        for e in events:
            self._announce(e)
        sp, pwm, diag = None, None, {}
        mav, tgt = (self.link.mav, self.link.target_system) if self.link.conn is not None else (None, 1)
        if action == safety.COMMAND:
            if auto:
                sp, pwm, diag = self.pipeline.tick(self.nav, now, self.period_s)
                if self.pipeline.progress.done:
                    return False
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
        self._last = (now, sp, pwm, diag)
        return True

    def run(self, max_duration_s: float | None = None) -> dict:
        self._open_log()
        start = self.clock.now()
        k = 0
        try:
            while self.running:
                t_start_wall = time.monotonic()
                alive = self.tick()
                work = time.monotonic() - t_start_wall
                self.stats.record(t_start_wall, work)
                now, sp, pwm, diag = self._last
                self._log_row(now, sp, pwm, diag, work * 1e6)
                if self.status_line:
                    self._print_status(now, sp, pwm)
                if not alive:
                    self.stop_reason = "mission complete"
                    break
                if (self.abort_on_fault or self.runaway) and self.safety_state.state == "released":
                    self.stop_reason = "aborted: " + "; ".join(self.safety_state.reasons)
                    break
                if max_duration_s is not None and now - start > max_duration_s:
                    self.stop_reason = "duration reached"
                    break
                k += 1
                deadline = start + k * self.period_s
                if deadline - self.clock.now() > 1.0:  # the clock went back (autopilot reboot): re-anchor
                    start, k = self.clock.now(), 0
                    deadline = start
                lateness = self.clock.now() - deadline
                if lateness > self.period_s:
                    self.stats.overruns += 1
                    if lateness > self.overrun_periods * self.period_s:
                        self._overrun_fault = True  # the loop was away: stop, release, resume as configured
                    if lateness > 3 * self.period_s:  # skip the missed ticks instead of bursting
                        k = int((self.clock.now() - start) / self.period_s) + 1
                        deadline = start + k * self.period_s
                self.clock.sleep_until(deadline)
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
        if self.link.conn is not None and self.backend is not None:
            self._announce(f"stop: {reason}")
            mav, tgt = self.link.mav, self.link.target_system
            speedup = max(1.0, self.clock.speedup)
            for frames, hold_s in ((lambda: self.backend.messages(mav, tgt, self.pipeline.neutral()),
                                    self.safety_params.neutral_hold_s),
                                   (lambda: self.backend.release(mav, tgt), RELEASE_REPEAT_S)):
                t_end = time.monotonic() + hold_s / speedup
                sent = 0
                while time.monotonic() < t_end or sent < 3:
                    self._send(frames())
                    sent += 1
                    self._pump()  # keep reading: a full receive queue must not stall the sends
                    time.sleep(self.period_s / speedup)
        if self._csv is not None:
            self._csv_file.close()
            self._csv = None
        if self.status_line:
            sys.stderr.write("\n")

    def _print_status(self, now, sp, pwm) -> None:
        wall = time.monotonic()
        if wall - self._last_status < 0.5:
            return
        self._last_status = wall
        nav = self.nav
        mode = "MANUAL" if self.custom_mode == self.manual_mode() else str(self.custom_mode)
        line = (f"\r{self.cfg.profile} {mode} {'ARMED' if self.armed else 'disarmed'} {self.safety_state.state:<8} "
                f"hb {self.link.heartbeat_age_s():4.1f}s att {nav.attitude_age_s(now):4.2f}s "
                f"pos {nav.position_age_s(now):4.2f}s | u {nav.surge_m_s:5.2f} m/s hdg {math.degrees(nav.heading_rad):6.1f} ")
        if sp is not None and sp.surge_m_s is not None:
            line += f"sp {sp.surge_m_s:4.2f} "
        if sp is not None and sp.heading_rad is not None:
            line += f"hdg_sp {math.degrees(sp.heading_rad):6.1f} "
        if pwm:
            line += "pwm " + " ".join(f"{p:4.0f}" for p in pwm)
        sys.stderr.write(line[:160].ljust(160))
        sys.stderr.flush()


def install_signal_handlers(app: Companion) -> None:
    def stop(signum, frame):
        app.running = False
        app.stop_reason = f"signal {signal.Signals(signum).name}"
    signal.signal(signal.SIGINT, stop)
    signal.signal(signal.SIGTERM, stop)
    signal.signal(signal.SIGHUP, stop)   # the terminal or SSH session closed: release too, do not just die
