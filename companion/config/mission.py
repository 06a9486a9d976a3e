"""Mission files (``params/missions/*.yaml``): a sequence of timed set-point steps.

Each step lasts ``duration_s`` and sets what its profile needs: ``surge_m_s`` and
``heading_deg`` (surge-heading), ``surge_m_s`` and ``roll_rate_deg_s`` (surge-roll), a
point to hold (``hold: here`` or ``north_m``/``east_m`` or ``lat_deg``/``lon_deg``) and a
``heading_deg`` (station-keeping), or ``waypoints`` as [lat, lon] pairs with ``speed_m_s``.
``heading_deg: here`` keeps the heading the boat has when the step starts.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from companion.config.schema import ConfigError, load_yaml_file, number, parse_section, resolve_param_file, text


@dataclass(frozen=True, kw_only=True)
class Waypoint:
    lat_deg: float = number(-90.0, 90.0)
    lon_deg: float = number(-180.0, 180.0)


@dataclass(frozen=True, kw_only=True)
class MissionStep:
    duration_s: float = number(0.1, 1e6)
    name: str = text(default="")
    surge_m_s: float | None = number(-10.0, 20.0, default=None)
    heading_deg: float | str | None = None
    roll_rate_deg_s: float | None = number(-360.0, 360.0, default=None)
    hold: str | None = text(default=None, doc="'here' to hold the position at the step's start")
    north_m: float | None = number(-1e6, 1e6, default=None)
    east_m: float | None = number(-1e6, 1e6, default=None)
    lat_deg: float | None = number(-90.0, 90.0, default=None)
    lon_deg: float | None = number(-180.0, 180.0, default=None)
    waypoints: tuple[Waypoint, ...] = ()
    speed_m_s: float | None = number(0.0, 20.0, default=None)
    neutral: str | None = text(default=None, doc="'yes': outputs neutral for the step")


@dataclass(frozen=True, kw_only=True)
class Mission:
    name: str = text()
    steps: tuple[MissionStep, ...]
    source: str = text(default="")


def parse_mission(data: dict, file: str | Path) -> Mission:
    m = parse_section(Mission, data, file)
    if not m.steps:
        raise ConfigError(file, "steps", "needs at least one step")
    for i, s in enumerate(m.steps):
        if isinstance(s.heading_deg, str) and s.heading_deg != "here":
            raise ConfigError(file, f"steps[{i}].heading_deg", "a number in -360 .. 360 or 'here'")
        if isinstance(s.heading_deg, (int, float)) and not -360 <= s.heading_deg <= 360:
            raise ConfigError(file, f"steps[{i}].heading_deg", f"{s.heading_deg} is out of range; allowed -360 .. 360")
        if s.hold is not None and s.hold != "here":
            raise ConfigError(file, f"steps[{i}].hold", "only 'here' is allowed")
        if s.neutral is not None and s.neutral != "yes":
            raise ConfigError(file, f"steps[{i}].neutral", "only 'yes' is allowed (leave it out otherwise)")
        if (s.lat_deg is None) != (s.lon_deg is None):
            raise ConfigError(file, f"steps[{i}]", "lat_deg and lon_deg go together: give both or neither")
        points = [k for k, v in (("hold", s.hold), ("north_m/east_m", s.north_m if s.north_m is not None else s.east_m),
                                 ("lat_deg/lon_deg", s.lat_deg)) if v is not None]
        kinds = points + [k for k, v in (("waypoints", s.waypoints or None), ("surge_m_s", s.surge_m_s),
                                         ("roll_rate_deg_s", s.roll_rate_deg_s)) if v is not None]
        if len(points) > 1 or (points and len(kinds) > len(points)) or ("waypoints" in kinds and len(kinds) > 1):
            raise ConfigError(file, f"steps[{i}]", f"sets {' and '.join(kinds)}: a step does one thing (a point to "
                              f"hold, waypoints, or surge with heading or roll rate); split it into two steps")
        if s.speed_m_s is not None and not s.waypoints:
            raise ConfigError(file, f"steps[{i}].speed_m_s", "is the speed along waypoints; without waypoints use "
                              "surge_m_s")
    return m


MISSION_DIR = Path(__file__).resolve().parents[2] / "params" / "missions"


def load_mission(name_or_path: str | Path) -> Mission:
    p = resolve_param_file(name_or_path, MISSION_DIR)
    return parse_mission(load_yaml_file(p), p)
