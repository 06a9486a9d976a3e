"""The UDP side of the bridge: one socket on 127.0.0.1, one reply per servo frame, to the
address the frame came from (ArduPilot's JSON readme: "reply to the IP and port the messages
were received from").  The firmware waits for each reply, so the time we take per frame sets
the pace: ``stats()`` reports it and the speed-up achieved."""
from __future__ import annotations

import csv
import logging
import socket
import time
from pathlib import Path

from sitl.bridge.lockstep import FrameAction, Lockstep
from sitl.bridge.plant import BridgePlant
from sitl.bridge.protocol import BadDatagram, decode_servo_frame, encode_state

log = logging.getLogger("sitl.bridge")
RECV_TIMEOUT_S = 0.2        # how often the loop looks at the stop flag while the firmware is silent
STATUS_EVERY_WALL_S = 10.0
MAX_DATAGRAM = 2048


def json_port(instance: int) -> int:
    """The firmware instance -I N sends its servo frames to UDP 9002 + 10 N (measured on the
    firmware in ../shared/ardupilot: "JSON control interface set to 127.0.0.1:9202" for -I 20)."""
    return 9002 + 10 * instance


class TruthLog:
    """The plant's truth every ``every_s`` of physics time, for checking the firmware's estimates."""

    FIELDS = ("time_s", "frame_count", "resets", "north_m", "east_m", "heading_deg", "surge_m_s", "sway_m_s",
              "yaw_rate_deg_s", "ground_speed_m_s")

    def __init__(self, path: Path, actuators: list[str], every_s: float = 0.02):
        self.file = open(path, "w", newline="")
        self.writer = csv.writer(self.file)
        self.writer.writerow(list(self.FIELDS) + [f"{a}_pwm_us" for a in actuators])
        self.every_s, self.next_s = every_s, 0.0

    def record(self, plant: BridgePlant, frame_count: int, resets: int) -> None:
        if plant.time_s + 1e-9 < self.next_s:
            return
        self.next_s = plant.time_s + self.every_s
        t = plant.truth()
        row = [f"{t['time_s']:.4f}", frame_count, resets] + [f"{t[k]:.5f}" for k in self.FIELDS[3:]]
        self.writer.writerow(row + [f"{p:.0f}" for p in plant.last_pwm_us])

    def restart(self) -> None:
        self.next_s = 0.0
        self.file.flush()

    def close(self) -> None:
        self.file.close()


class BridgeServer:
    def __init__(self, plant: BridgePlant, host: str = "127.0.0.1", port: int = 9002,
                 truth: TruthLog | None = None):
        self.plant, self.truth = plant, truth
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind((host, port))
        self.sock.settimeout(RECV_TIMEOUT_S)
        self.address = self.sock.getsockname()
        self.lockstep = Lockstep()
        self.running = True
        self.last_reply: bytes | None = None
        self.bad_datagrams = 0
        self.frame_rate_hz: int | None = None
        self.step_wall_s: list[float] = []      # per stepped frame: receive -> reply sent
        self._sim_s_total = 0.0                 # physics time over all resets
        self._started = None

    def handle(self, data: bytes, peer) -> bytes | None:
        """One datagram in, the reply out (None: nothing to answer)."""
        try:
            frame = decode_servo_frame(data)
        except BadDatagram as exc:
            self.bad_datagrams += 1
            log.warning("ignored a datagram from %s:%s: %s", peer[0], peer[1], exc)
            return None
        verdict = self.lockstep.classify(frame.frame_count, peer)
        if verdict.action is FrameAction.REPEAT:
            # no new time: the state we sent for this frame, again (see lockstep.py)
            return self.last_reply if self.last_reply is not None else encode_state(self.plant.body_state())
        if verdict.action is FrameAction.RESET:
            log.warning("firmware restarted (%s): plant reset to the start (at rest, heading north, seed %d)",
                        verdict.reason, self.plant.seed)
            self.plant.reset()
            if self.truth is not None:
                self.truth.restart()
        elif verdict.lost_frames:
            log.warning("%s: stepping once (the firmware's clock follows our timestamps)", verdict.reason)
        if frame.frame_rate_hz != self.frame_rate_hz:
            log.info("frame rate %d Hz from the firmware: plant step %.4f s%s", frame.frame_rate_hz,
                     1.0 / frame.frame_rate_hz, "" if self.frame_rate_hz is None else f" (was {self.frame_rate_hz} Hz)")
            self.frame_rate_hz = frame.frame_rate_hz
        if self._started is None:
            self._started = time.monotonic()   # the speed-up counts from the firmware's first frame
        if verdict.first:
            log.info("first servo frame %d from %s:%s (magic %d, %d channels)", frame.frame_count, peer[0], peer[1],
                     frame.magic, len(frame.pwm_us))
        dt_s = 1.0 / frame.frame_rate_hz
        state = self.plant.step(frame.pwm_us, dt_s)
        self._sim_s_total += dt_s
        if self.truth is not None:
            self.truth.record(self.plant, frame.frame_count, self.lockstep.resets)
        self.last_reply = encode_state(state)
        return self.last_reply

    def serve(self, exit_after_wall_s: float | None = None) -> None:
        start = last_status = time.monotonic()
        while self.running:
            try:
                data, peer = self.sock.recvfrom(MAX_DATAGRAM)
            except socket.timeout:
                now = time.monotonic()
                if exit_after_wall_s is not None and now - start > exit_after_wall_s:
                    break
                continue
            except InterruptedError:
                continue
            t0 = time.perf_counter()
            reply = self.handle(data, peer)
            if reply is not None:
                try:
                    self.sock.sendto(reply, peer)
                except OSError as exc:
                    log.warning("reply to %s:%s failed: %s", peer[0], peer[1], exc)
                self.step_wall_s.append(time.perf_counter() - t0)
                if len(self.step_wall_s) > 200_000:
                    del self.step_wall_s[:100_000]
            now = time.monotonic()
            if now - last_status > STATUS_EVERY_WALL_S:
                last_status = now
                s = self.stats()
                log.info("physics %.1f s, speed-up %.1fx, step %.0f us mean, frames %d, repeats %d, lost %d, resets %d",
                         s["sim_s"], s["speedup"], s["step_us_mean"], s["frames"], s["repeats"], s["lost_frames"],
                         s["resets"])
            if exit_after_wall_s is not None and now - start > exit_after_wall_s:
                break

    def stats(self) -> dict:
        wall = time.monotonic() - self._started if self._started is not None else 0.0
        steps = sorted(self.step_wall_s[-20000:])
        ls = self.lockstep
        return {"frames": ls.frames, "repeats": ls.repeats, "lost_frames": ls.lost, "resets": ls.resets,
                "bad_datagrams": self.bad_datagrams, "frame_rate_hz": self.frame_rate_hz,
                "sim_s": round(self._sim_s_total, 3), "wall_s": round(wall, 3),
                "speedup": round(self._sim_s_total / wall, 2) if wall > 0 else 0.0,
                "step_us_mean": round(1e6 * sum(steps) / len(steps), 1) if steps else 0.0,
                "step_us_p99": round(1e6 * steps[int(0.99 * (len(steps) - 1))], 1) if steps else 0.0}

    def close(self) -> None:
        self.sock.close()
        if self.truth is not None:
            self.truth.close()
