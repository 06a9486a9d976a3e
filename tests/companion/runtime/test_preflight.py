"""The refusals before arming that depend only on the autopilot's parameters."""
from types import SimpleNamespace

import pytest

from companion.runtime import preflight


def _app(params, output="rc-override", rate_hz=50.0):
    p = preflight.PreflightInput(dict(params), output, sysid=255, period_s=1.0 / rate_hz)
    return SimpleNamespace(preflight_problems=lambda: preflight.problems(p))


BASE = {"SYSID_MYGCS": 255, "RC_OPTIONS": 0}


@pytest.mark.parametrize("override_time,fragments", [
    (3.0, ["RC_OVERRIDE_TIME is 3 s", "for 3 s", "param set RC_OVERRIDE_TIME 1", "--set-override-timeout"]),
    (1.5, ["RC_OVERRIDE_TIME is 1.5 s"]),
    (-1.0, ["RC_OVERRIDE_TIME is -1 s", "forever"]),
    (0.0, ["overrides are disabled"]),
    (0.04, ["shorter than three control periods"]),
    (1.0, []),
    (0.5, []),
])
def test_override_timeout_must_be_short(override_time, fragments):
    problems = _app({**BASE, "RC_OVERRIDE_TIME": override_time}).preflight_problems()
    text = "; ".join(problems)
    assert bool(problems) == bool(fragments), text
    for f in fragments:
        assert f in text


def test_servo_output_does_not_depend_on_the_override_timeout():
    assert _app({**BASE, "RC_OVERRIDE_TIME": 3.0}, output="servo").preflight_problems() == []
