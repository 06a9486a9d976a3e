"""The controller file's gains as MAVLink parameters (the companion's component answers the
parameter protocol with them).  Pure: names, ranges and the new ``Controller`` from a change.

Exposed: every number of the loops (surge, sway, yaw_rate, roll_rate, heading, station's position
loops and its weathervane, seed002) and of guidance, named ``<SECTION>_<FIELD>`` within MAVLink's
16 characters (``SURGE_ETA``, ``ALONG_S11``, ``GUID_LOOKAHEAD``).  Left out on purpose: ``safety``
(limits the operator should not loosen from a tablet mid-mission), the allocator's settings
(``station.actuator_time_constant_s`` ... are built into the allocator at start), choices and
text, and optional gains the file leaves unset (``k``: derived from ``eta`` until the file sets it).
A change is validated by parsing the whole changed controller with the YAML's own schema, so a
refusal reads as the file's would ("key 'surge.eta': 1e+05 is out of range; allowed 0 .. 1e+04").
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

import yaml

from companion.config.controller import Controller
from companion.config.schema import ConfigError, parse_section

PARAM_ID_CHARS = 16
SECTIONS = (("surge", "SURGE"), ("sway", "SWAY"), ("yaw_rate", "YAWR"), ("roll_rate", "ROLLR"), ("heading", "HDG"),
            ("station.along", "ALONG"), ("station.lateral", "LATP"), ("station.seed002", "S002"),
            ("station", "STN"), ("guidance", "GUID"))
NOT_LIVE = {"station": ("actuator_time_constant_s", "fast_response_time_s", "fin_response_time_s",
                        "thruster_dead_zone", "thruster_dead_zone_demand_s", "thruster_dead_zone_start_s",
                        "rudder_min_speed_m_s", "lateral_weight", "steering_priority")}
SHORT = {"observer_bandwidth_rad_s": "OBS_BW", "observer_order": "OBS_ORD", "observer_filter_s": "OBS_FILT",
         "measurement_filter_s": "FILT_S", "coupling_filter_s": "CPL_FILT",
         "integral_per_s": "INT", "reference_time_constant_s": "REF_TC", "gain_per_s": "GAIN",
         "max_yaw_rate_deg_s": "MAX_RATE", "max_speed_m_s": "MAX_SPD", "integral_limit_m_s": "INT_LIM",
         "weathervane_time_constant_s": "WV_TC", "weathervane_min_force_n": "WV_MIN_F",
         "weathervane_position_gain": "WV_GAIN", "weathervane_reference_force_n": "WV_REF_F",
         "weathervane_error_dead_band_m": "WV_ERR_DB", "weathervane_fast_angle_deg": "WV_FAST",
         "lookahead_m": "LOOKAHEAD", "acceptance_radius_m": "ACC_RAD", "stopping_decel_m_s2": "STOP_DECEL",
         "brake_decel_m_s2": "BRAKE_DECEL",
         "alpha1_mm_s": "ALPHA1",
         "alpha2_rad_s": "ALPHA2", "s11_s": "S11", "s12_s2": "S12", "s21_per_s": "S21",
         "prediction_s": "PRED_S"}


@dataclass(frozen=True)
class ParamSpec:
    name: str            # MAVLink param_id
    key: str             # the YAML's dotted key
    lo: float
    hi: float
    integer: bool
    value: float


def _get(obj, dotted: str):
    for part in dotted.split("."):
        obj = getattr(obj, part)
    return obj


def table(controller: Controller) -> tuple[ParamSpec, ...]:
    out = []
    for path, prefix in SECTIONS:
        section = _get(controller, path)
        for f in dataclasses.fields(section):
            meta = f.metadata
            if meta.get("kind") not in ("number", "integer") or f.name in NOT_LIVE.get(path, ()):
                continue
            value = getattr(section, f.name)
            if value is None:
                continue
            name = f"{prefix}_{SHORT.get(f.name, f.name.upper())}"
            assert len(name) <= PARAM_ID_CHARS, name
            out.append(ParamSpec(name, f"{path}.{f.name}", meta["lo"], meta["hi"], meta["kind"] == "integer",
                                 float(value)))
    return tuple(out)


def as_dict(controller: Controller) -> dict:
    """The controller as its YAML mapping (what ``load_controller`` reads back)."""
    def plain(v):
        if dataclasses.is_dataclass(v):
            return {f.name: plain(getattr(v, f.name)) for f in dataclasses.fields(v) if getattr(v, f.name) is not None}
        if isinstance(v, tuple):
            return [plain(x) for x in v]
        if isinstance(v, str):
            return str(v)     # NamedEnum -> its text
        return v
    return plain(controller)


def with_value(controller: Controller, spec: ParamSpec, value: float, where: str = "PARAM_SET") -> Controller:
    """The controller with ``spec`` set to ``value``; ``ConfigError`` (the YAML's message) if not allowed."""
    data = as_dict(controller)
    node = data
    *parents, leaf = spec.key.split(".")
    for p in parents:
        node = node.setdefault(p, {})
    node[leaf] = int(value) if spec.integer and float(value).is_integer() else float(value)
    return parse_section(Controller, data, where)


def write_yaml(controller: Controller, path: Path, note: str) -> None:
    data = as_dict(controller)
    data["source"] = (data.get("source", "") + "\n" + note).strip()
    Path(path).write_text(yaml.safe_dump(data, sort_keys=False, width=110))


__all__ = ["ParamSpec", "table", "with_value", "write_yaml", "as_dict", "ConfigError"]
