"""The pygame stick source against a joystick SDL itself provides (SDL_JoystickAttachVirtual):
a real SDL device, driven through SDL's API, read back through pygame."""
import ctypes
import glob
import os

import pytest

pygame = pytest.importorskip("pygame")

from companion.config.joystick import load_joystick  # noqa: E402
from companion.manual import button_events, command  # noqa: E402
from companion.runtime.joystick import PygameJoystick  # noqa: E402


class FakeClock:
    t = 5.0

    def now(self):
        return self.t


@pytest.fixture
def sdl():
    os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
    libs = glob.glob(os.path.join(os.path.dirname(pygame.__file__), os.pardir, "pygame.libs", "libSDL2-2*.so*"))
    if not libs:
        pytest.skip("pygame's bundled SDL not found")
    lib = ctypes.CDLL(libs[0])              # the same library object pygame has loaded
    lib.SDL_JoystickOpen.restype = ctypes.c_void_p
    lib.SDL_JoystickClose.argtypes = [ctypes.c_void_p]
    lib.SDL_JoystickSetVirtualAxis.argtypes = [ctypes.c_void_p, ctypes.c_int, ctypes.c_int16]
    lib.SDL_JoystickSetVirtualButton.argtypes = [ctypes.c_void_p, ctypes.c_int, ctypes.c_uint8]
    yield lib
    pygame.quit()


def _attach(lib):
    pygame.joystick.init()
    index = lib.SDL_JoystickAttachVirtual(1, 4, 8, 0)    # a game-controller type: 4 axes, 8 buttons
    assert index >= 0
    return index, lib.SDL_JoystickOpen(index)


def test_sticks_buttons_unplug_and_replug(sdl):
    clock = FakeClock()
    pygame.display.init()
    index, handle = _attach(sdl)
    js = PygameJoystick(clock)
    cfg = load_joystick("gamepad")          # surge on axis 1 (inverted), A = button 0 toggles
    sdl.SDL_JoystickSetVirtualAxis(handle, 1, -32767)       # left stick fully up
    sdl.SDL_JoystickSetVirtualButton(handle, 4, 1)          # dead-man held
    st = js.poll()
    assert st.connected and st.stamp_s == 5.0
    assert st.axes[1] == pytest.approx(-1.0, abs=1e-4) and 4 in st.buttons
    assert command(cfg, st).surge == pytest.approx(1.0, abs=1e-3)
    # a tap shorter than a tick: down and up between two polls still counts as a press
    sdl.SDL_JoystickSetVirtualButton(handle, 0, 1)
    pygame.event.pump()
    sdl.SDL_JoystickSetVirtualButton(handle, 0, 0)
    st2 = js.poll()
    assert 0 not in st2.buttons and st2.pressed == frozenset({0})
    assert button_events(cfg, st.buttons, st2.buttons, st2.pressed).toggle_mode
    # unplugged: not connected (the safety layer then goes neutral in MANUAL)
    sdl.SDL_JoystickClose(handle)
    assert sdl.SDL_JoystickDetachVirtual(index) == 0
    assert not js.poll().connected
    # plugged back: read again
    index, handle = _attach(sdl)
    sdl.SDL_JoystickSetVirtualAxis(handle, 3, 16384)
    st3 = js.poll()
    assert st3.connected and st3.axes[3] == pytest.approx(0.5, abs=1e-3)
    sdl.SDL_JoystickClose(handle)
    sdl.SDL_JoystickDetachVirtual(index)
