"""The start-up handshake with the autopilot (I/O, on the clock's wall face): parameters read by
name, SET_MESSAGE_INTERVAL one at a time with its COMMAND_ACK, the rate actually served, the
EKF wait, MANUAL mode and arming, and ``--set-override-timeout``.

The decisions are pure and live elsewhere (``companion.firmware``: rates, readiness;
``runtime.preflight``: refusals); this module only asks and waits.  Every refusal is a
``StartupError`` whose message says why and what to change.
"""
from __future__ import annotations

import logging
from typing import Callable

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from companion import firmware
from companion.runtime.preflight import MAX_OVERRIDE_TIME_S, OVERRIDE_FIX, override_time_ok
from companion.runtime.telemetry import MSG_IDS, Telemetry

log = logging.getLogger("companion")

ROVER_MANUAL, SUB_MANUAL = 0, 19
STREAMS_HZ = {"GPS_RAW_INT": 5.0, "GLOBAL_POSITION_INT": 10.0, "SYS_STATUS": 1.0, "RC_CHANNELS": 10.0,
              "SERVO_OUTPUT_RAW": 10.0, "SYSTEM_TIME": 2.0, "HOME_POSITION": 0.2, "EKF_STATUS_REPORT": 2.0}
PARAM_ASKS = 4              # PARAM_REQUEST_READs per name before a silent name counts as absent
PARAM_BATCH = 10            # reads in flight at once (ArduPilot queues only a few)
ACK_TIMEOUT_S = 0.5         # wall seconds for one COMMAND_ACK
ACK_TRIES = 5              # a lossy radio loses some commands or their ACKs
NAV_READY_TIMEOUT_S = 120.0  # vehicle seconds: real Rover's EKF takes ~20-40 s after boot to use GPS


class StartupError(RuntimeError):
    """The companion refuses to start; the message says why and what to change."""


def manual_mode(frame: str) -> int:
    return SUB_MANUAL if frame == "sub" else ROVER_MANUAL


def wanted_streams(rate_hz: float) -> dict[str, float]:
    return dict(STREAMS_HZ, ATTITUDE=rate_hz)   # attitude at the loop's rate, the rest slower


class Handshake:
    """Asks the autopilot and waits for its answers.  ``pump`` drains the link into ``tel``;
    ``stopped`` returns the reason when a signal asked the companion to stop, else ''."""

    def __init__(self, link, clock, tel: Telemetry, pump: Callable[[], list], stopped: Callable[[], str]):
        self.link, self.clock, self.tel, self.pump, self.stopped = link, clock, tel, pump, stopped

    # ----- waiting ------------------------------------------------------------------------------
    def wait(self, predicate, timeout_s: float, what: str) -> None:
        clock = self.clock
        deadline = clock.wall() + timeout_s
        while clock.wall() < deadline:
            reason = self.stopped()
            if reason:  # SIGINT/SIGTERM while starting: stop before anything is armed
                raise StartupError(f"stopped ({reason}) while waiting for {what}")
            self.link.heartbeat_if_due()
            self.pump()
            if predicate():
                return
            clock.sleep(0.005)
        raise StartupError(f"timed out after {timeout_s:g} s waiting for {what}")

    def wait_command(self, build, done, what: str, tries: int = 10) -> None:
        for _ in range(tries):
            self.link.send(build())
            try:
                self.wait(done, 1.0, what)
                return
            except StartupError:
                if self.stopped():
                    raise
                continue
        texts = "; ".join(self.tel.statustexts[-3:])
        raise StartupError(f"the autopilot refused {what}" + (f" ({texts})" if texts else ""))

    # ----- parameters ---------------------------------------------------------------------------
    def read_params(self, names: list[str], optional: tuple[str, ...] = (), timeout_s: float = 15.0) -> None:
        """PARAM_REQUEST_READ by name, a few in flight at a time, each asked up to PARAM_ASKS
        times.  ArduPilot stays silent for a name it does not have, so an ``optional`` name
        that never answers is simply absent; a required one is refused with the right words."""
        mav, tgt, clock, params = self.link.mav, self.link.target_system, self.clock, self.tel.params
        wanted = list(dict.fromkeys(list(names) + list(optional)))
        required = set(names)
        asks = {n: 0 for n in wanted}
        answered_before = len(params)
        deadline = clock.wall() + timeout_s
        while clock.wall() < deadline:
            # a required name is asked again until the deadline: over a lossy radio four silent
            # asks are not proof that it is absent (20 % loss each way loses 36 % of the round trips)
            pending = [n for n in wanted if n not in params and (asks[n] < PARAM_ASKS or n in required)]
            if not pending:
                break
            batch = sorted(pending, key=lambda n: asks[n])[:PARAM_BATCH]
            for n in batch:
                self.link.send(mav.param_request_read_encode(tgt, 1, n.encode(), -1))
                asks[n] += 1
            t_batch = clock.wall() + 0.25
            while clock.wall() < t_batch and not all(n in params for n in batch):
                self.link.heartbeat_if_due()
                self.pump()
                clock.sleep(0.003)
        t_late = clock.wall() + 0.3  # the last replies of a slow link
        while clock.wall() < t_late and any(n not in params for n in names):
            self.pump()
            clock.sleep(0.005)
        missing = [n for n in names if n not in params]
        if missing:
            answered_any = len(params) > answered_before or any(n in params for n in wanted)
            raise StartupError(firmware.missing_params_message(missing, answered_any, max(asks[n] for n in missing)))

    def shorten_override_timeout(self, period_s: float) -> None:
        """--set-override-timeout: PARAM_SET RC_OVERRIDE_TIME to the safe value when it is longer,
        never lapses, is 0 (overrides off) or shorter than three periods, and believe it only from
        the autopilot's PARAM_VALUE echo."""
        params = self.tel.params
        ot = params.get("RC_OVERRIDE_TIME", 3.0)
        if override_time_ok(ot, period_s):
            return
        mav, tgt = self.link.mav, self.link.target_system
        params.pop("RC_OVERRIDE_TIME", None)
        for _ in range(5):
            self.link.send(mav.param_set_encode(tgt, 1, b"RC_OVERRIDE_TIME", MAX_OVERRIDE_TIME_S,
                                                mavlink2.MAV_PARAM_TYPE_REAL32))
            try:
                self.wait(lambda: "RC_OVERRIDE_TIME" in params, 1.0, "the RC_OVERRIDE_TIME echo")
            except StartupError:
                if self.stopped():
                    raise
                continue
            if abs(params["RC_OVERRIDE_TIME"] - MAX_OVERRIDE_TIME_S) < 1e-3:
                log.warning("set RC_OVERRIDE_TIME %g s (was %g s)", MAX_OVERRIDE_TIME_S, ot)
                return
            break
        got = params.get("RC_OVERRIDE_TIME")
        raise StartupError(f"the autopilot did not take RC_OVERRIDE_TIME {MAX_OVERRIDE_TIME_S:g} (it answered "
                           f"{'nothing' if got is None else f'{got:g}'}); set it on the autopilot: {OVERRIDE_FIX}")

    # ----- streams ------------------------------------------------------------------------------
    def _interval(self, name: str, hz: float):
        mav, tgt = self.link.mav, self.link.target_system
        return mav.command_long_encode(tgt, 1, mavlink2.MAV_CMD_SET_MESSAGE_INTERVAL, 0,
                                       MSG_IDS[name], 1e6 / hz, 0, 0, 0, 0, 0)

    def send_stream_requests(self, wanted: dict[str, float]) -> None:
        for name, hz in wanted.items():
            self.link.send(self._interval(name, hz))

    def interval_command(self, name: str, hz: float) -> int | None:
        """One SET_MESSAGE_INTERVAL and its COMMAND_ACK (ArduPilot's ACK does not name the
        message, so one at a time); the MAV_RESULT, or None when no ACK came."""
        clock, acks = self.clock, self.tel.acks
        for _ in range(ACK_TRIES):
            acks.clear()
            self.link.send(self._interval(name, hz))
            deadline = clock.wall() + ACK_TIMEOUT_S
            while clock.wall() < deadline:
                self.link.heartbeat_if_due()
                self.pump()
                for a in acks:
                    # ours only: with --gcs a ground station's own requests are answered on this link too
                    if (a.command == mavlink2.MAV_CMD_SET_MESSAGE_INTERVAL
                            and getattr(a, "target_system", 0) in (0, self.link.sysid)
                            and getattr(a, "target_component", 0) in (0, self.link.compid)):
                        return int(a.result)
                clock.sleep(0.002)
        return None

    def request_streams(self, rate_hz: float, rate_explicit: bool) -> tuple[dict, float | None]:
        """Each stream's ACK checked; ATTITUDE falls back to the fastest rate accepted and the
        loop follows it (or refuses with the fix, see ``firmware.decide_loop_rate``).  Returns
        (name -> (Hz asked last, MAV_RESULT or -1), the loop rate to follow or None)."""
        mav, tgt = self.link.mav, self.link.target_system
        results: dict[str, tuple[float, int]] = {}
        accepted_att: float | None = None
        att_unanswered = False
        for hz in firmware.rate_candidates_hz(rate_hz):
            result = self.interval_command("ATTITUDE", hz)
            results["ATTITUDE"] = (hz, -1 if result is None else result)
            if result == mavlink2.MAV_RESULT_ACCEPTED:
                accepted_att = hz
                break
            denied = [t for t in self.tel.statustexts[-4:] if "too fast" in t or "SCHED_LOOP_RATE" in t]
            log.warning("ATTITUDE at %g Hz: %s%s", hz, "no COMMAND_ACK" if result is None else f"MAV_RESULT {result}",
                        f" ({' '.join(denied)})" if denied else "")
            att_unanswered = result is None
            if result != mavlink2.MAV_RESULT_DENIED:
                break  # no answer, or not a rate problem: slower will not help
        for name, hz in STREAMS_HZ.items():
            result = self.interval_command(name, hz)
            results[name] = (hz, -1 if result is None else result)
        served = ", ".join(f"{n} {hz:g} Hz {'ok' if r == 0 else ('no ACK' if r < 0 else f'result {r}')}"
                           for n, (hz, r) in results.items())
        log.info("streams: %s", served)
        if not any(r == 0 for _, r in results.values()):  # an older autopilot: the stream groups
            log.warning("SET_MESSAGE_INTERVAL not accepted; falling back to REQUEST_DATA_STREAM")
            for stream, hz in ((mavlink2.MAV_DATA_STREAM_EXTRA1, rate_hz),
                               (mavlink2.MAV_DATA_STREAM_EXTENDED_STATUS, 5),
                               (mavlink2.MAV_DATA_STREAM_POSITION, 10),
                               (mavlink2.MAV_DATA_STREAM_RC_CHANNELS, 10)):
                self.link.send(mav.request_data_stream_encode(tgt, 1, stream, int(hz), 1))
            return results, None
        if att_unanswered:  # every try or its ACK lost: keep the rate; the served rate is measured below
            log.warning("ATTITUDE at %g Hz: no COMMAND_ACK after %d tries; keeping the loop rate", rate_hz,
                        ACK_TRIES)
            return results, None
        decision = firmware.decide_loop_rate(rate_hz, accepted_att, rate_explicit)
        if decision.outcome is firmware.RateOutcome.REFUSED:
            raise StartupError(decision.message)
        if decision.outcome is firmware.RateOutcome.FOLLOWED:
            log.warning("%s", decision.message)
            return results, decision.loop_hz
        log.info("%s", decision.message)
        return results, None

    def measure_attitude_rate(self, span_s: float = 1.0) -> float:
        """ATTITUDE per second of the autopilot's own time (time_boot_ms, so TCP bursts and a
        sped-up SITL do not count) over ``span_s``: what is served, not what was accepted."""
        clock, tel = self.clock, self.tel
        tel.att_boot_ms = []
        wall_end = clock.wall() + span_s / max(1.0, clock.speedup) + 3.0
        try:
            while clock.wall() < wall_end:
                self.link.heartbeat_if_due()
                self.pump()
                b = tel.att_boot_ms
                if len(b) >= 2 and b[-1] - b[0] >= span_s * 1000.0:
                    break
                clock.sleep(0.002)
            b = tel.att_boot_ms
            return (len(b) - 1) / ((b[-1] - b[0]) / 1000.0) if len(b) >= 2 and b[-1] > b[0] else 0.0
        finally:
            tel.att_boot_ms = None
            tel.att.clear()

    def follow_served_rate(self, rate_hz: float, rate_explicit: bool) -> tuple[float, float | None]:
        """What arrives, measured on the autopilot's clock (twice when short, so one slow second at
        boot does not count); the loop follows it down the ladder, or refuses an explicit --rate.
        Returns (the rate served, the loop rate to follow or None)."""
        served = self.measure_attitude_rate()
        if served < firmware.SERVED_FRACTION * rate_hz:
            served = max(served, self.measure_attitude_rate(2.0))
        log.info("ATTITUDE served at %.1f Hz (loop %g Hz)", served, rate_hz)
        decision = firmware.decide_served_rate(rate_hz, served, rate_explicit)
        if decision.outcome is firmware.RateOutcome.REFUSED:
            raise StartupError(decision.message)
        if decision.outcome is firmware.RateOutcome.FOLLOWED:
            log.warning("%s", decision.message)
            self.interval_command("ATTITUDE", decision.loop_hz)  # evenly paced at the rate we run
            return served, decision.loop_hz
        return served, None

    # ----- navigation and arming ----------------------------------------------------------------
    def wait_nav_ready(self, arm: bool) -> None:
        """A mission starts only once the autopilot's EKF uses GPS (and its pre-arm checks pass
        when we are to arm): until then real Rover's position is junk and it refuses GUIDED."""
        clock, tel = self.clock, self.tel
        t0 = clock.now()
        wall_end = clock.wall() + NAV_READY_TIMEOUT_S / max(1.0, clock.speedup) + 10.0
        last_note = -1.0
        tel.last_fix = None   # the fix seen from here on
        while True:
            self.link.heartbeat_if_due()
            self.pump()
            r = firmware.NavReadiness(tel.ekf_flags, tel.last_fix, None if (tel.armed or not arm) else tel.prearm_ok)
            reasons = firmware.not_ready_reasons(r)
            waited = clock.now() - t0
            if not reasons:
                if waited > 0.5:
                    log.warning("navigation ready after %.1f s (EKF flags %s)", waited,
                                "n/a" if tel.ekf_flags is None else f"0x{tel.ekf_flags:x}")
                return
            if waited - last_note >= 5.0:
                last_note = waited
                log.warning("waiting for the autopilot's navigation: %s", "; ".join(reasons))
            if waited > NAV_READY_TIMEOUT_S or clock.wall() > wall_end:
                texts = "; ".join(tel.statustexts[-3:])
                raise StartupError(f"navigation not ready after {waited:.0f} s: {'; '.join(reasons)}"
                                   + (f" (autopilot: {texts})" if texts else "")
                                   + "; check the GPS antenna and wait for a 3D fix before starting")
            clock.sleep(0.01)
            tel.clear_observations()

    def set_manual_and_arm(self, mode: int) -> None:
        mav, tgt, tel = self.link.mav, self.link.target_system, self.tel
        self.wait_command(lambda: mav.command_long_encode(tgt, 1, mavlink2.MAV_CMD_DO_SET_MODE, 0,
                                                          mavlink2.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, mode,
                                                          0, 0, 0, 0, 0),
                          lambda: tel.custom_mode == mode, "MANUAL mode")
        self.wait_command(lambda: mav.command_long_encode(tgt, 1, mavlink2.MAV_CMD_COMPONENT_ARM_DISARM, 0,
                                                          1, 0, 0, 0, 0, 0, 0),
                          lambda: tel.armed, "arming")
