"""Stick shaping and button edges (pure), and the Linux js_event reader on a real FIFO."""
import os
import struct

import pytest

from companion.config.joystick import AxisMap, Axes, Buttons, JoystickConfig
from companion.manual import StickState, button_events, command, deadman_held, shape, stick_fresh
from companion.runtime.joystick import JS_AXIS, JS_BUTTON, JS_INIT, LinuxJoystick


class FakeClock:
    def __init__(self):
        self.t = 0.0

    def now(self):
        return self.t


CFG = JoystickConfig(name="t", source="linux", device="x", timeout_s=0.5,
                     axes=Axes(surge=AxisMap(axis=1, invert=True, deadzone=0.1, expo=0.5),
                               yaw=AxisMap(axis=3, scale=0.5)),
                     buttons=Buttons(toggle_mode=0, deadman=4, arm=7))


def test_shape_deadzone_expo_invert_scale():
    m = CFG.axes.surge
    assert shape(-0.05, m) == 0.0                       # inside the dead zone
    assert shape(-1.0, m) == pytest.approx(1.0)         # inverted, full
    x = (0.55 - 0.1) / 0.9                              # rescaled past the dead zone
    assert shape(-0.55, m) == pytest.approx(0.5 * x + 0.5 * x ** 3)
    assert shape(0.8, CFG.axes.yaw) == pytest.approx(0.5 * (0.8 - 0.05) / 0.95)  # default 5 % dead zone


def test_command_buttons_deadman_and_freshness():
    st = StickState({1: -1.0, 3: 0.2}, frozenset({4}), 10.0)
    c = command(CFG, st)
    assert c.surge == pytest.approx(1.0) and c.yaw == pytest.approx(0.5 * 0.15 / 0.95) and c.lateral == 0.0
    ev = button_events(CFG, frozenset(), frozenset({0, 7}))
    assert ev.toggle_mode and ev.arm and not ev.disarm
    assert not button_events(CFG, frozenset({0}), frozenset({0})).toggle_mode  # held: no new press
    assert deadman_held(CFG, st) and not deadman_held(CFG, StickState({}, frozenset(), 10.0))
    assert stick_fresh(CFG, st, 10.4) and not stick_fresh(CFG, st, 10.6)


def test_linux_js_events_through_a_fifo(tmp_path):
    fifo = tmp_path / "js0"
    os.mkfifo(fifo)
    clock = FakeClock()
    js = LinuxJoystick(str(fifo), clock)
    assert not js.poll().connected           # nobody writing yet: the FIFO opens but has no writer
    w = os.open(fifo, os.O_RDWR | os.O_NONBLOCK)  # a writer that does not wait for the reader (Linux)
    rec = struct.Struct("<IhBB")
    os.write(w, rec.pack(1, 0, JS_AXIS | JS_INIT, 1) + rec.pack(2, -32767, JS_AXIS, 1) + rec.pack(3, 1, JS_BUTTON, 0))
    clock.t = 1.0
    st = js.poll()
    assert st.connected and st.axes[1] == pytest.approx(-1.0) and st.buttons == frozenset({0})
    os.write(w, rec.pack(4, 0, JS_BUTTON, 0) + rec.pack(5, 16384, JS_AXIS, 3)[:5])   # a partial record
    st = js.poll()
    assert st.buttons == frozenset() and 3 not in st.axes
    os.write(w, rec.pack(5, 16384, JS_AXIS, 3)[5:])
    assert js.poll().axes[3] == pytest.approx(0.5, abs=1e-4)
    os.close(w)                              # unplugged
    st = js.poll()
    assert not st.connected and st.axes == {}
