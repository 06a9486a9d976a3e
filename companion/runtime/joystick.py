"""Stick sources for the manual override: the Linux joystick device, pygame, or MANUAL_CONTROL.

Linux: the kernel's ``struct js_event`` records (u32 time ms, s16 value, u8 type, u8 number;
type 1 button, 2 axis, 0x80 initial state) read non-blocking from /dev/input/jsN (a FIFO in
the tests).  The kernel reports changes only, so a resting stick is silent: the device counts
as connected while it is open, and unplugged on EOF or ENODEV (then reopened).
MAVLink: MANUAL_CONTROL from trusted systems (x, y, z, r in -1000..1000; buttons bit mask),
which QGroundControl sends continuously, so silence longer than the timeout counts as lost.
"""
from __future__ import annotations

import errno
import logging
import os
import struct

from companion.manual import StickState

log = logging.getLogger("companion")
JS_EVENT = struct.Struct("<IhBB")
JS_BUTTON, JS_AXIS, JS_INIT = 0x01, 0x02, 0x80


class LinuxJoystick:
    def __init__(self, device: str, clock):
        self.device, self.clock = device, clock
        self.fd: int | None = None
        self.axes: dict[int, float] = {}
        self.buttons: set[int] = set()
        self.stamp_s: float | None = None
        self._buf = b""
        self._pressed: set[int] = set()

    def _open(self) -> None:
        try:
            self.fd = os.open(self.device, os.O_RDONLY | os.O_NONBLOCK)
            self.stamp_s = self.clock.now()
        except OSError:
            self.fd = None

    def poll(self) -> StickState:
        if self.fd is None:
            self._open()
        if self.fd is not None:
            while True:
                try:
                    data = os.read(self.fd, 4096)
                except BlockingIOError:
                    break
                except OSError as exc:
                    if exc.errno in (errno.ENODEV, errno.EIO):
                        data = b""
                    else:
                        raise
                if not data:  # EOF: the FIFO's writer went away, or the device was unplugged
                    os.close(self.fd)
                    self.fd = None
                    self.axes, self.buttons = {}, set()
                    break
                self._buf += data
                now = self.clock.now()
                while len(self._buf) >= JS_EVENT.size:
                    _t, value, etype, number = JS_EVENT.unpack_from(self._buf)
                    self._buf = self._buf[JS_EVENT.size:]
                    kind = etype & ~JS_INIT
                    if kind == JS_AXIS:
                        self.axes[number] = max(-1.0, value / 32767.0)
                    elif kind == JS_BUTTON:
                        if value:
                            self.buttons.add(number)
                            if not etype & JS_INIT:
                                self._pressed.add(number)
                        else:
                            self.buttons.discard(number)
                    self.stamp_s = now
        connected = self.fd is not None
        # a resting stick sends nothing: while the device is open, its state is current
        pressed, self._pressed = frozenset(self._pressed), set()
        return StickState(dict(self.axes), frozenset(self.buttons), self.clock.now() if connected else self.stamp_s,
                          connected, pressed)


class PygameJoystick:
    """For platforms without /dev/input/js*: joystick ``index`` as SDL (through pygame) finds it.

    SDL reports unplugging and plugging as events; a press is taken from JOYBUTTONDOWN, so a
    click shorter than a tick still counts.  The onboard computer has no display, and SDL's
    event pump needs a video driver: the dummy one unless the environment names another."""

    def __init__(self, clock, index: int = 0):
        os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
        os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")   # stdout belongs to the companion's report
        import pygame  # optional dependency: only for this source
        self.pygame, self.clock, self.index = pygame, clock, index
        pygame.display.init()
        pygame.joystick.init()
        self.js = None
        self._pressed: set[int] = set()
        self._open()

    def _open(self) -> None:
        if self.js is None and self.pygame.joystick.get_count() > self.index:
            self.js = self.pygame.joystick.Joystick(self.index)
            log.info("joystick: %s", self.js.get_name())

    def poll(self) -> StickState:
        pg = self.pygame
        for ev in pg.event.get():
            if ev.type == pg.JOYDEVICEREMOVED and self.js is not None and ev.instance_id == self.js.get_instance_id():
                self.js = None
                self._pressed.clear()
            elif ev.type == pg.JOYBUTTONDOWN and self.js is not None and ev.instance_id == self.js.get_instance_id():
                self._pressed.add(ev.button)
        self._open()
        if self.js is None:
            return StickState(connected=False)
        axes = {i: self.js.get_axis(i) for i in range(self.js.get_numaxes())}
        buttons = frozenset(i for i in range(self.js.get_numbuttons()) if self.js.get_button(i))
        pressed, self._pressed = frozenset(self._pressed), set()
        return StickState(axes, buttons, self.clock.now(), True, pressed)


class MavlinkManualControl:
    def __init__(self, clock, trusted_sysids: tuple[int, ...]):
        self.clock, self.trusted = clock, set(trusted_sysids)
        self.state = StickState(connected=True)
        self.ignored = 0
        self._pressed: set[int] = set()

    def observe(self, msg) -> None:
        if msg.get_type() != "MANUAL_CONTROL":
            return
        if msg.get_srcSystem() not in self.trusted:
            self.ignored += 1
            return
        axes = {0: msg.x / 1000.0, 1: msg.y / 1000.0, 2: msg.z / 1000.0, 3: msg.r / 1000.0}
        buttons = frozenset(i for i in range(16) if msg.buttons & (1 << i))
        self._pressed |= buttons - self.state.buttons
        self.state = StickState(axes, buttons, self.clock.now(), True)

    def poll(self) -> StickState:
        pressed, self._pressed = frozenset(self._pressed), set()
        s = self.state
        return StickState(s.axes, s.buttons, s.stamp_s, s.connected, pressed)
