"""A UDP proxy between the companion and the SITL that can drop, lose and delay datagrams."""
from __future__ import annotations

import heapq
import random
import select
import socket
import threading
import time


class UdpProxy(threading.Thread):
    """Listens on ``port`` for the companion (its udpout peer) and relays to the SITL's udpin port."""

    def __init__(self, sitl_port: int, seed: int = 1):
        super().__init__(daemon=True)
        self.front = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.front.bind(("127.0.0.1", 0))
        self.port = self.front.getsockname()[1]
        self.back = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.back.bind(("127.0.0.1", 0))
        self.sitl = ("127.0.0.1", sitl_port)
        self.client = None
        self.drop = False
        self.loss = 0.0
        self.delay_s = 0.0
        self.rng = random.Random(seed)
        self.running = True
        self._queue: list = []
        self.passed = self.lost = 0

    def _schedule(self, sock, data, addr):
        if self.drop or self.rng.random() < self.loss:
            self.lost += 1
            return
        heapq.heappush(self._queue, (time.monotonic() + self.delay_s, id(data), sock, data, addr))

    def run(self):
        while self.running:
            timeout = 0.002 if self._queue else 0.05
            r, _, _ = select.select([self.front, self.back], [], [], timeout)
            for s in r:
                data, addr = s.recvfrom(65536)
                if s is self.front:
                    self.client = addr
                    self._schedule(self.back, data, self.sitl)
                elif self.client is not None:
                    self._schedule(self.front, data, self.client)
            now = time.monotonic()
            while self._queue and self._queue[0][0] <= now:
                _, _, sock, data, addr = heapq.heappop(self._queue)
                sock.sendto(data, addr)
                self.passed += 1

    def stop(self):
        self.running = False
        self.join(2)
        self.front.close()
        self.back.close()
