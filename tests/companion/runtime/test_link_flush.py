"""Closing a TCP link must not lose its last frames (the release) to a slow autopilot.

A plain close() with unread incoming data sends RST, and the kernel drops what is still queued
for a peer that has not taken it yet; ``flush_before_close`` half-closes and waits instead."""
import socket
import threading
import time

import pytest

from companion.runtime.link import flush_before_close

pytestmark = pytest.mark.integration
RELEASE = b"R" * 50


class _Conn:  # what pymavlink's mavtcp looks like: the socket is .port
    def __init__(self, sock):
        self.port = sock


def _close_with_queue(flush: bool) -> tuple[bytes, str]:
    srv = socket.socket()
    srv.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)  # a slow reader's small window
    srv.bind(("127.0.0.1", 0))
    srv.listen(1)
    cli = socket.create_connection(srv.getsockname())
    peer, _ = srv.accept()
    peer.setblocking(False)
    try:
        peer.send(b"t" * 100_000)   # telemetry the companion has not read: close() would send RST
    except BlockingIOError:
        pass
    cli.setblocking(False)
    try:
        for _ in range(60):
            cli.send(b"d" * 1000)    # commands still queued on our side
    except BlockingIOError:
        pass
    cli.setblocking(True)
    cli.sendall(RELEASE)
    got: list = []

    def slow_autopilot():
        peer.setblocking(True)
        peer.settimeout(3.0)
        try:
            while True:
                time.sleep(0.005)
                d = peer.recv(2048)
                if not d:
                    got.append("eof")
                    return
                got.append(d)
        except OSError as exc:
            got.append(type(exc).__name__)
    t = threading.Thread(target=slow_autopilot)
    t.start()
    if flush:
        flush_before_close(_Conn(cli), 3.0)
    cli.close()
    t.join(5.0)
    peer.close()
    srv.close()
    return b"".join(x for x in got if isinstance(x, bytes)), next(x for x in reversed(got) if isinstance(x, str))


def test_plain_close_loses_the_release_and_the_flush_delivers_it():
    data, end = _close_with_queue(flush=False)
    assert end == "ConnectionResetError" and not data.endswith(RELEASE)   # the failure, reproduced
    data, end = _close_with_queue(flush=True)
    assert end == "eof" and data.endswith(RELEASE)
