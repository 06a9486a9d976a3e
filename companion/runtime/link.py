"""The MAVLink link to the autopilot: URLs users know, an onboard-computer heartbeat, reconnects,
and a .tlog of both directions that pymavlink's mavlogdump reads."""
from __future__ import annotations

import logging
import socket
import struct
from pathlib import Path

from pymavlink import mavutil
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from companion import statustext
from companion.runtime.clock import wall_clock
from companion.runtime.framing import FastPack, FrameSplitter, RawFrame, decode

log = logging.getLogger("companion")

MAV_COMP_ID_ONBOARD_COMPUTER = 191
DEFAULT_SYSID = 255  # ArduPilot's default MAV_GCS_SYSID (SYSID_MYGCS up to 4.6): overrides from here are accepted


def pymavlink_url(url: str) -> tuple[str, int | None]:
    """Accept ``/dev/ttyACM0,115200``, ``serial:/dev/ttyAMA0:921600``, ``udpin:H:P``, ``udpout:H:P``,
    ``tcp:H:P`` (and pymavlink's other forms) and return (device, baud)."""
    if url.startswith("serial:"):
        dev, _, baud = url[len("serial:"):].rpartition(":")
        if not dev or not baud.isdigit():
            raise ValueError(f"{url!r}: expected serial:DEVICE:BAUD")
        return dev, int(baud)
    if "," in url and not url.startswith(("udp", "tcp")):
        dev, baud = url.split(",", 1)
        if not baud.isdigit():
            raise ValueError(f"{url!r}: expected DEVICE,BAUD")
        return dev, int(baud)
    if url.startswith(("udpin:", "udpout:", "udp:", "tcp:", "tcpin:")) or url.startswith("/dev/"):
        return url, None
    raise ValueError(f"{url!r}: expected /dev/ttyX,BAUD, serial:DEV:BAUD, udpin:H:P, udpout:H:P or tcp:H:P")


class TlogWriter:
    """Each record: 8-byte big-endian microseconds since the epoch, then the raw frame."""

    FLUSH_S = 0.5  # a SIGKILL loses at most this much

    def __init__(self, path: Path, clock=None):
        self.clock = clock or wall_clock()
        self.f = open(path, "wb")
        self._flushed = self.clock.wall()

    def write(self, frame: bytes) -> None:
        self.f.write(struct.pack(">Q", int(self.clock.unix() * 1e6)) + frame)
        if self.clock.wall() - self._flushed >= self.FLUSH_S:
            self.f.flush()
            self._flushed = self.clock.wall()

    def close(self) -> None:
        self.f.close()


def use_mavlink2(conn):
    """MAVLink 2 from the first frame (overrides of channels 9-18, signing and the extensions need
    it; pymavlink's own dialect is MAVLink 1 until it hears a MAVLink 2 frame, or unless the
    MAVLINK20 environment variable was set before it was imported): the connection's encoder
    and parser are the v2 dialect's, chosen here instead of through the environment."""
    conn.mav = mavlink2.MAVLink(conn, srcSystem=conn.source_system, srcComponent=conn.source_component)
    conn.mav.robust_parsing = True
    conn.WIRE_PROTOCOL_VERSION = mavlink2.WIRE_PROTOCOL_VERSION
    conn.first_byte = False   # pymavlink's own switch (which sets MAVLINK20 in the environment) never runs
    return conn


def read_bytes(conn) -> bytes:
    """Every byte waiting on a pymavlink connection, non-blocking."""
    chunks = []
    for _ in range(64):
        data = conn.recv(65536)
        if not data:
            break
        chunks.append(bytes(data))
    return b"".join(chunks)


def read_frames(conn) -> list:
    """Every frame waiting on a pymavlink connection, decoded: raw bytes first, then one parse
    (far cheaper than recv_msg per message).  BAD_DATA is left for the caller to skip."""
    data = read_bytes(conn)
    return (conn.mav.parse_buffer(data) or []) if data else []


# what the link itself reads: HEARTBEAT (the autopilot's system id, mode, arming, and its age)
LINK_READS = frozenset({"HEARTBEAT"})
_HEARTBEAT_ID = mavlink2.MAVLINK_MSG_ID_HEARTBEAT


def signature_accepted(mav, frame: RawFrame) -> bool:
    """MAVLink 2 signing on a frame the link does not decode: pymavlink's own check and
    accounting (``MAVLink.decode``'s signing block: the same counters, the same
    ``allow_unsigned_callback``), so that an undecoded frame is routed only when a decoded one
    would have been accepted."""
    signing = mav.signing
    signed = frame.header_len == 10 and bool(frame.buf[2] & 0x01)
    if signed:
        signing.sig_count += 1
    if signing.secret_key is None:
        return True
    accepted = False
    if signed:
        accepted = mav.check_signature(bytearray(frame.buf), frame.src_system, frame.src_component)
        if accepted:
            signing.goodsig_count += 1
        else:
            signing.badsig_count += 1
    if not accepted and signing.allow_unsigned_callback is not None:
        accepted = signing.allow_unsigned_callback(mav, frame.msgid)
        if accepted:
            signing.unsigned_count += 1
        else:
            signing.reject_count += 1
    return accepted


class HeartbeatMessage(FastPack, mavlink2.MAVLink_heartbeat_message):
    """The companion's HEARTBEAT, one a second: the same message each time (one per link),
    packed by ``framing.FastPack``."""

    def __init__(self):
        super().__init__(mavutil.mavlink.MAV_TYPE_ONBOARD_CONTROLLER, mavutil.mavlink.MAV_AUTOPILOT_INVALID, 0, 0,
                         mavutil.mavlink.MAV_STATE_ACTIVE, 3)


FLUSH_GRACE_S = 0.15  # after the peer's TCP acknowledged our bytes: time for its loop to read them


def _unacked_bytes(sock) -> int | None:
    try:
        import fcntl
        import termios
        return struct.unpack("i", fcntl.ioctl(sock.fileno(), termios.TIOCOUTQ, b"\0\0\0\0"))[0]
    except (OSError, ImportError, AttributeError):
        return None


def flush_before_close(conn, timeout_s: float, clock=None) -> None:
    """TCP: a close() with unread incoming data sends RST, and the peer drops what it has not
    read yet (the release frames, once in several runs).  So: half-close (FIN after our data),
    keep reading, and close only when the peer closed too or has acknowledged every byte and
    had FLUSH_GRACE_S to read them.  Serial: wait for the output buffer to drain."""
    sock = getattr(conn, "port", None)
    if sock is None:
        return
    if not isinstance(sock, socket.socket):
        if hasattr(sock, "flush"):
            sock.flush()
        return
    if sock.type != socket.SOCK_STREAM:
        return
    try:
        sock.shutdown(socket.SHUT_WR)
    except OSError:
        return
    sock.setblocking(False)
    clock = clock or wall_clock()
    deadline = clock.wall() + timeout_s
    acked_at = None
    while clock.wall() < deadline:
        try:
            if sock.recv(65536) == b"":
                return  # the peer closed: it has read everything
        except BlockingIOError:
            pass
        except OSError:
            return
        if acked_at is None and _unacked_bytes(sock) == 0:
            acked_at = clock.wall()
        if acked_at is not None and clock.wall() - acked_at >= FLUSH_GRACE_S:
            return
        clock.sleep(0.005)


class AutopilotLink:
    def __init__(self, url: str, clock, sysid: int = DEFAULT_SYSID, compid: int = MAV_COMP_ID_ONBOARD_COMPUTER,
                 tlog: Path | None = None, signing_key: bytes | None = None):
        self.url, self.sysid, self.compid, self.clock = url, sysid, compid, clock
        self.device, self.baud = pymavlink_url(url)
        self.tlog = TlogWriter(tlog, clock) if tlog else None
        self.signing_key = signing_key
        self.conn = None
        self.target_system = 1
        self.last_frame_s: float | None = None       # companion clock: the autopilot's last frame of any kind
        self.last_heartbeat_s: float | None = None   # its last HEARTBEAT (mode, armed)
        self.last_heartbeat = None
        self._next_own_heartbeat = 0.0
        self._heartbeat = HeartbeatMessage()
        self._reopen_at = 0.0
        self.open_error = ""          # why the last open failed (for the refusal's one line)
        self._opened_once = False
        self._splitter = FrameSplitter()
        self.decode_ids: frozenset[int] | None = None   # None: decode every message
        self.frames: list = []        # the last poll's accepted frames in order (decoded or RawFrame)

    def decode_only(self, names) -> None:
        """Decode only these messages (and what the link reads itself); the others are kept
        as ``RawFrame`` in ``frames`` for the ground station and the .tlog, unchanged."""
        self.decode_ids = frozenset(getattr(mavlink2, f"MAVLINK_MSG_ID_{n}") for n in set(names) | LINK_READS)

    def _connect(self):
        """The pymavlink connection (an in-process world gives its own, over bytes in memory)."""
        # one connect attempt, no pymavlink auto-reconnect: its retries sleep and would stall
        # the control loop; this class reopens on its own schedule instead
        kw = {"source_system": self.sysid, "source_component": self.compid}
        if self.device.startswith("tcp:"):
            kw["retries"] = 0
        if self.baud:
            kw["baud"] = self.baud
        return use_mavlink2(mavutil.mavlink_connection(self.device, **kw))

    def open(self) -> bool:
        try:
            self.conn = self._connect()
            self._splitter = FrameSplitter()   # a new connection: no tail from the old one
            if self.signing_key:
                self.conn.setup_signing(self.signing_key, sign_outgoing=True)
            if self.tlog:
                link = self

                def _sent(msg, _orig=self.conn.mav.send):
                    _orig(msg)
                    link.tlog.write(bytes(msg.get_msgbuf()))
                self.conn.mav.send = _sent
            self._opened_once = True
            return True
        except (OSError, ValueError) as exc:
            # before the first open the caller reports it (one line); afterwards each retry is news
            (log.warning if self._opened_once else log.debug)("cannot open %s: %s", self.url, exc)
            self.open_error = getattr(exc, "strerror", None) or str(exc)
            self.conn = None
            self._reopen_at = self.clock.wall() + 1.0
            return False

    @property
    def mav(self):
        return self.conn.mav

    def close(self, flush_timeout_s: float = 1.0) -> None:
        """Close after what was sent has reached the autopilot: the last frames are the release."""
        if self.conn is not None:
            try:
                flush_before_close(self.conn, flush_timeout_s, self.clock)
                self.conn.close()
            except OSError:
                pass
        if self.tlog:
            self.tlog.close()

    def heartbeat_age_s(self) -> float:
        """Since the autopilot's last HEARTBEAT (its mode and arming state)."""
        return float("inf") if self.last_heartbeat_s is None else self.clock.now() - self.last_heartbeat_s

    def silence_s(self) -> float:
        """Since the autopilot's last frame of any kind: what the link-lost failsafe watches (one lost
        1 Hz HEARTBEAT on a lossy radio is not a lost link)."""
        return float("inf") if self.last_frame_s is None else self.clock.now() - self.last_frame_s

    STREAM_SILENCE_REOPEN_S = 3.0

    def poll(self) -> list:
        """Every message waiting, non-blocking; reopens a lost device after a pause."""
        self.frames = []
        if self.conn is None:
            if self.clock.wall() >= self._reopen_at:
                self.open()
            return []
        stream = not self.device.startswith(("udp", "udpin", "udpout"))
        if (stream and self.last_frame_s is not None
                and self.silence_s() > self.STREAM_SILENCE_REOPEN_S * max(1.0, getattr(self.clock, "speedup", 1.0))):
            log.warning("nothing from the autopilot on %s for %.1f s: reopening", self.url, self.silence_s())
            self.close_conn()
            self.last_frame_s = None
            return []
        try:
            data = read_bytes(self.conn)
        except (OSError, ValueError) as exc:
            log.warning("link %s: %s; reopening", self.url, exc)
            self.close_conn()
            return []
        return self._accept(self._splitter.split(data) if data else [])

    def _accept(self, raw: list[RawFrame]) -> list:
        """The frames of one read: the wanted ones decoded into pymavlink's messages
        (``framing.decode``; with a signing key by pymavlink itself, which checks the signature),
        the others kept whole; each accepted frame to the .tlog as it came.
        Returns the decoded messages; ``frames`` holds every accepted frame in order."""
        mav, wanted, now = self.conn.mav, self.decode_ids, None
        out, frames = [], []
        for f in raw:
            if wanted is None or f.msgid in wanted:
                try:
                    msg = decode(mav, f)
                except Exception as exc:  # a malformed frame (or a bad signature) must never stop the loop
                    log.debug("link %s: %s dropped: %s", self.url, f.get_type(), exc)
                    continue
                out.append(msg)
                frames.append(msg)
            elif signature_accepted(mav, f):
                frames.append(f)
            else:
                continue
            if self.tlog:
                self.tlog.write(f.buf)
            if f.src_component != 1:
                continue
            if (f.msgid == _HEARTBEAT_ID
                    and msg.type not in (mavutil.mavlink.MAV_TYPE_GCS, mavutil.mavlink.MAV_TYPE_ONBOARD_CONTROLLER)):
                self.target_system = f.src_system
                self.last_frame_s = self.last_heartbeat_s = now = self.clock.now() if now is None else now
                self.last_heartbeat = msg
            elif self.last_heartbeat is not None and f.src_system == self.target_system:
                # any frame from the autopilot proves it alive: one lost 1 Hz heartbeat on a lossy
                # radio must not stop the boat; its HEARTBEAT's own age is checked separately
                self.last_frame_s = now = self.clock.now() if now is None else now
        self.frames = frames
        return out

    def close_conn(self) -> None:
        try:
            self.conn.close()
        except (OSError, AttributeError):
            pass
        self.conn = None
        self._reopen_at = self.clock.wall() + 1.0

    def send(self, msg) -> None:
        if self.conn is None:
            return
        try:
            self.conn.mav.send(msg)
        except (OSError, ValueError) as exc:
            log.warning("send on %s failed: %s", self.url, exc)
            self.close_conn()

    def write_raw(self, frame: bytes) -> None:
        """Pass on a frame from the ground station unchanged (routing, as BlueOS does)."""
        if self.conn is not None:
            try:
                self.conn.write(frame)
            except OSError:
                self.close_conn()

    def heartbeat_if_due(self) -> None:
        now = self.clock.now()  # 1 Hz of the loop's clock: vehicle seconds against a sped-up SITL
        if self.conn is not None and (now >= self._next_own_heartbeat or now < self._next_own_heartbeat - 2.0):
            self._next_own_heartbeat = now + 1.0
            self.send(self._heartbeat)

    def statustext(self, text: str, severity: int = mavutil.mavlink.MAV_SEVERITY_WARNING) -> None:
        """Whole: a text over 50 characters goes as MAVLink 2 chunks (``companion.statustext``)."""
        if self.conn is not None:
            self._text_id = statustext.next_id(getattr(self, "_text_id", 0))
            for c in statustext.chunks(text, self._text_id):
                self.send(self.mav.statustext_encode(severity, c.text, c.id, c.chunk_seq))


class GcsLink:
    """The ground station's endpoint on the companion (e.g. ``udpin:0.0.0.0:14550`` over the boat's
    Wi-Fi): everything from the autopilot is passed to it, everything from it to the autopilot,
    except MANUAL_CONTROL, which the companion turns into its own commands."""

    def __init__(self, url: str):
        device, baud = pymavlink_url(url)
        kw = {"source_system": 255, "source_component": MAV_COMP_ID_ONBOARD_COMPUTER}
        if baud:
            kw["baud"] = baud
        self.conn = use_mavlink2(mavutil.mavlink_connection(device, **kw))

    def poll(self) -> list:
        try:
            msgs = read_frames(self.conn)
        except Exception as exc:  # a ground station's bad bytes never stop the loop
            log.warning("gcs link: %r", exc)
            return []
        return [m for m in msgs if m.get_type() != "BAD_DATA"]

    def forward_to_gcs(self, msgs: list) -> None:
        for m in msgs:
            try:
                self.conn.write(bytes(m.get_msgbuf()))
            except OSError:
                pass

    def close(self) -> None:
        self.conn.close()
