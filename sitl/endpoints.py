"""MAVLink transports of the simulated autopilot, each behaving like an autopilot serial port.

``tcpin:HOST:PORT`` listens (every accepted connection is a link with its own streams),
``udpout:HOST:PORT`` sends to a ground station and hears its replies, ``udpin:HOST:PORT``
listens and answers the last peer, ``pty`` opens a pseudo-terminal whose slave path is the
"serial port" a client opens.  Port 0 asks the kernel for a free port (printed at start).
Malformed bytes never stop a link: the parser skips them and is rebuilt if it ever throws.
"""
from __future__ import annotations

import errno
import logging
import os
import socket
import time
import tty

from pymavlink.dialects.v20 import ardupilotmega as mavlink

log = logging.getLogger("sitl")


# With signing on, ArduPilot still takes these unsigned (a radio's status, a GCS being seen).
UNSIGNED_ALLOWED = {mavlink.MAVLINK_MSG_ID_HEARTBEAT, mavlink.MAVLINK_MSG_ID_RADIO_STATUS}
_link_ids = iter(range(1, 256))


class Link:
    """One MAVLink channel: its own encoder (sequence numbers, sysid) and parser."""

    def __init__(self, name: str, signing_key: bytes | None = None):
        self.name = name
        self.signing_key = signing_key
        self.mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
        if signing_key is not None:
            self.mav.signing.secret_key = signing_key
            self.mav.signing.sign_outgoing = True
            self.mav.signing.link_id = next(_link_ids)
            # signing timestamps count 10 us units since 2015-01-01; receivers refuse old ones
            self.mav.signing.timestamp = int((time.time() - 1420070400) * 100000)
        self._new_parser()
        self.closed = False
        self.bytes_in = self.bad_frames = 0

    def _new_parser(self) -> None:
        self._parser = mavlink.MAVLink(None)
        self._parser.robust_parsing = True
        if self.signing_key is not None:  # unsigned or wrongly signed frames come out as BAD_DATA
            self._parser.signing.secret_key = self.signing_key
            self._parser.signing.allow_unsigned_callback = lambda mav, msg_id: msg_id in UNSIGNED_ALLOWED

    def decode(self, data: bytes) -> list:
        self.bytes_in += len(data)
        try:
            msgs = self._parser.parse_buffer(data) or []
        except Exception as exc:  # pymavlink can throw on pathological input; never let it stop us
            log.debug("%s: parser reset after %r", self.name, exc)
            self.bad_frames += 1
            self._new_parser()
            return []
        good = []
        for m in msgs:
            if m.get_type() == "BAD_DATA":
                self.bad_frames += 1
            else:
                good.append(m)
        return good

    def send(self, msg) -> None:
        if not self.closed:
            self.write(msg.pack(self.mav))

    def write(self, data: bytes) -> None:
        raise NotImplementedError


class StreamOutput:
    """Byte-stream output that never cuts a frame: what the kernel does not take now waits for
    the next write; past MAX_PENDING (a reader that stopped reading) it is dropped whole."""
    MAX_PENDING = 65536

    def __init__(self, raw_write):
        self._raw_write = raw_write
        self._pending = bytearray()

    def write(self, data: bytes) -> None:
        if len(self._pending) + len(data) > self.MAX_PENDING:
            self._pending.clear()
        self._pending += data
        try:
            n = self._raw_write(bytes(self._pending))
        except (BlockingIOError, InterruptedError):
            return
        del self._pending[:n]


class TcpLink(Link):
    def __init__(self, conn: socket.socket, addr, signing_key: bytes | None = None):
        super().__init__(f"tcp {addr[0]}:{addr[1]}", signing_key)
        self.sock = conn
        self._out = StreamOutput(conn.send)
        conn.setblocking(False)
        conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)

    def fileno(self) -> int:
        return self.sock.fileno()

    def read(self) -> bytes | None:
        try:
            data = self.sock.recv(65536)
        except (BlockingIOError, InterruptedError):
            return b""
        except OSError:
            return None
        return data or None  # b"" from recv means the peer closed

    def write(self, data: bytes) -> None:
        try:
            self._out.write(data)
        except OSError:
            self.closed = True

    def close(self) -> None:
        self.closed = True
        self.sock.close()


class TcpServer:
    def __init__(self, host: str, port: int, signing_key: bytes | None = None):
        self.signing_key = signing_key
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self.sock.bind((host, port))
        self.sock.listen(4)
        self.sock.setblocking(False)
        self.address = self.sock.getsockname()
        self.describe = f"tcpin {self.address[0]}:{self.address[1]}"

    def fileno(self) -> int:
        return self.sock.fileno()

    def accept(self) -> TcpLink | None:
        try:
            conn, addr = self.sock.accept()
        except (BlockingIOError, InterruptedError):
            return None
        return TcpLink(conn, addr, self.signing_key)

    def close(self) -> None:
        self.sock.close()


class UdpLink(Link):
    """udpout (fixed peer) or udpin (answers whoever spoke last)."""

    def __init__(self, mode: str, host: str, port: int, signing_key: bytes | None = None):
        super().__init__(f"{mode} {host}:{port}", signing_key)
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.setblocking(False)
        if mode == "udpin":
            self.sock.bind((host, port))
            self.peer = None
            host, port = self.sock.getsockname()
        else:
            self.sock.bind(("127.0.0.1" if host.startswith("127.") else "0.0.0.0", 0))
            self.peer = (host, port)
        self.mode = mode
        self.describe = f"{mode} {host}:{port}"

    def fileno(self) -> int:
        return self.sock.fileno()

    def read(self) -> bytes:
        chunks = []
        while True:
            try:
                data, addr = self.sock.recvfrom(65536)
            except (BlockingIOError, InterruptedError):
                break
            except OSError:  # e.g. ICMP port unreachable from a udpout peer not yet listening
                break
            if self.mode == "udpin":
                self.peer = addr
            chunks.append(data)
        return b"".join(chunks)

    def write(self, data: bytes) -> None:
        if self.peer is None:
            return
        try:
            self.sock.sendto(data, self.peer)
        except OSError:
            pass

    def close(self) -> None:
        self.closed = True
        self.sock.close()


class PtyLink(Link):
    def __init__(self, signing_key: bytes | None = None):
        self.master, self._slave = os.openpty()
        tty.setraw(self._slave)  # no echo, no line discipline: a clean 8-bit serial line
        os.set_blocking(self.master, False)
        self.path = os.ttyname(self._slave)
        super().__init__(f"pty {self.path}", signing_key)
        self._out = StreamOutput(lambda data: os.write(self.master, data))
        self.describe = f"serial {self.path}"

    def fileno(self) -> int:
        return self.master

    def read(self) -> bytes:
        try:
            return os.read(self.master, 65536)
        except (BlockingIOError, InterruptedError):
            return b""
        except OSError as exc:
            if exc.errno == errno.EIO:  # nobody has the port open
                return b""
            raise

    def write(self, data: bytes) -> None:
        try:
            self._out.write(data)
        except OSError:
            pass

    def close(self) -> None:
        self.closed = True
        for fd in (self.master, self._slave):
            try:
                os.close(fd)
            except OSError:
                pass


def open_endpoint(url: str, signing_key: bytes | None = None):
    """A TcpServer or a Link, from ``tcpin:H:P``, ``udpout:H:P``, ``udpin:H:P`` or ``pty``."""
    if url in ("pty", "serial:pty"):
        return PtyLink(signing_key)
    kind, _, rest = url.partition(":")
    host, _, port = rest.rpartition(":")
    if kind not in ("tcpin", "udpout", "udpin", "udp") or not host or not port.isdigit():
        raise ValueError(f"endpoint {url!r}: expected tcpin:HOST:PORT, udpout:HOST:PORT, udpin:HOST:PORT or pty")
    if kind == "tcpin":
        return TcpServer(host, int(port), signing_key)
    return UdpLink("udpout" if kind in ("udpout", "udp") else "udpin", host, int(port), signing_key)
