"""Generic validation of YAML mappings into frozen dataclasses.

Each dataclass field declares its allowed range or choices in ``metadata`` (see ``number``,
``integer``, ``choice``, ``text``).  Parsing rejects unknown keys, missing required keys,
wrong types and out-of-range values with a ``ConfigError`` that names the file, the dotted
key and what is allowed, so a user can fix the file without reading the code.
"""
from __future__ import annotations

import dataclasses
import math
import types
import typing
from pathlib import Path
from typing import Any

import yaml


class ConfigError(ValueError):
    """A parameter file is wrong; the message names file, key and what is allowed."""

    def __init__(self, file: str | Path, key: str, problem: str):
        self.file, self.key, self.problem = str(file), key, problem
        super().__init__(f"{file}: key '{key}': {problem}")


def number(lo: float = -math.inf, hi: float = math.inf, doc: str = "", **kw) -> dataclasses.Field:
    """A float field with an inclusive allowed range."""
    return dataclasses.field(metadata={"kind": "number", "lo": lo, "hi": hi, "doc": doc}, **kw)


def integer(lo: int, hi: int, doc: str = "", **kw) -> dataclasses.Field:
    return dataclasses.field(metadata={"kind": "integer", "lo": lo, "hi": hi, "doc": doc}, **kw)


def choice(options: tuple[str, ...], doc: str = "", **kw) -> dataclasses.Field:
    return dataclasses.field(metadata={"kind": "choice", "options": options, "doc": doc}, **kw)


def text(doc: str = "", **kw) -> dataclasses.Field:
    return dataclasses.field(metadata={"kind": "text", "doc": doc}, **kw)


def resolve_param_file(name_or_path: str | Path, directory: Path) -> Path:
    """A file given by name (``mu_asv``) means ``<directory>/mu_asv.yaml``; a path is itself."""
    p = Path(name_or_path)
    if p.suffix in (".yaml", ".yml") or p.exists():
        if not p.exists() and p.parent == Path(".") and (directory / p.name).exists():
            return directory / p.name   # "mu_asv.yaml" given by name with its suffix
        if not p.exists():
            raise ConfigError(p, "<file>", f"no such file; {_choices(directory)}")
        return p
    named = directory / f"{name_or_path}.yaml"
    if not named.exists():
        raise ConfigError(name_or_path, "<file>", f"no such file or name; {_choices(directory)}")
    return named


def _choices(directory: Path) -> str:
    names = sorted(q.stem for q in directory.glob("*.yaml"))
    return f"choose a name from {directory.parent.name}/{directory.name}/ ({', '.join(names)}) or give a file's path"


def load_yaml_file(path: str | Path) -> dict:
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text())
    except OSError as exc:
        raise ConfigError(path, "<file>", f"cannot be read: {exc.strerror}") from exc
    except UnicodeDecodeError:
        raise ConfigError(path, "<file>", "is not a text (YAML) file; give a .yaml parameter file") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        what = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise ConfigError(path, "<file>", f"is not valid YAML{where}: {what}; give a .yaml parameter file") from exc
    if not isinstance(data, dict):
        raise ConfigError(path, "<root>", "must be a mapping of keys to values")
    return data


def _fmt_range(lo: float, hi: float) -> str:
    return f"{lo:g} .. {hi:g}"


def _parse_value(f: dataclasses.Field, ftype: Any, value: Any, file: str, key: str) -> Any:
    meta = f.metadata
    origin = typing.get_origin(ftype)
    if dataclasses.is_dataclass(ftype):
        return parse_section(ftype, value, file, key)
    if ftype is bool:
        if not isinstance(value, bool):
            raise ConfigError(file, key, f"must be true or false, got {value!r}")
        return value
    if origin is tuple:  # tuple[Section, ...]: a YAML list of mappings
        (item_type, _ellipsis) = typing.get_args(ftype)
        if not isinstance(value, list):
            raise ConfigError(file, key, f"must be a list, got {type(value).__name__}")
        if dataclasses.is_dataclass(item_type):
            return tuple(parse_section(item_type, v, file, f"{key}[{i}]") for i, v in enumerate(value))
        return tuple(_parse_scalar(meta, v, file, f"{key}[{i}]") for i, v in enumerate(value))
    return _parse_scalar(meta, value, file, key)


def _parse_scalar(meta: typing.Mapping, value: Any, file: str, key: str) -> Any:
    kind = meta.get("kind", "text")
    if kind in ("number", "integer"):
        lo, hi = meta["lo"], meta["hi"]
        allowed = f"a {'whole ' if kind == 'integer' else ''}number in {_fmt_range(lo, hi)}"
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(file, key, f"must be {allowed}, got {type(value).__name__} {value!r}")
        if kind == "integer" and not float(value).is_integer():
            raise ConfigError(file, key, f"must be {allowed}, got {value!r}")
        if not (lo <= value <= hi) or (isinstance(value, float) and math.isnan(value)):
            raise ConfigError(file, key, f"{value!r} is out of range; allowed {_fmt_range(lo, hi)}")
        return int(value) if kind == "integer" else float(value)
    if kind == "choice":
        if value not in meta["options"]:
            raise ConfigError(file, key, f"{value!r} is not allowed; choose one of {', '.join(meta['options'])}")
        return value
    if not isinstance(value, str):
        raise ConfigError(file, key, f"must be text, got {type(value).__name__}")
    return value


def parse_section(cls: type, data: Any, file: str | Path, prefix: str = "") -> Any:
    """Build the frozen dataclass ``cls`` from a YAML mapping, validating every key."""
    file = str(file)
    where = prefix or "<root>"
    if not isinstance(data, dict):
        raise ConfigError(file, where, f"must be a mapping, got {type(data).__name__}")
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls)}
    for name in data:
        if name not in fields:
            raise ConfigError(file, f"{prefix}.{name}" if prefix else str(name),
                              f"unknown key; allowed keys here: {', '.join(fields)}")
    kwargs = {}
    for name, f in fields.items():
        key = f"{prefix}.{name}" if prefix else name
        if name not in data:
            if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
                meta = f.metadata
                hint = ""
                if meta.get("kind") in ("number", "integer"):
                    hint = f" (allowed {_fmt_range(meta['lo'], meta['hi'])})"
                raise ConfigError(file, key, f"is required but missing{hint}")
            continue
        ftype = hints[name]
        if typing.get_origin(ftype) in (typing.Union, types.UnionType):  # Optional[...]
            args = [a for a in typing.get_args(ftype) if a is not type(None)]
            if data[name] is None:
                kwargs[name] = None
                continue
            if set(args) == {float, str}:  # a number or a keyword; the section's checker validates it
                value = data[name]
                if isinstance(value, bool) or not isinstance(value, (int, float, str)):
                    raise ConfigError(file, key, f"must be a number or text, got {type(value).__name__}")
                kwargs[name] = float(value) if isinstance(value, (int, float)) else value
                continue
            ftype = args[0]
        kwargs[name] = _parse_value(f, ftype, data[name], file, key)
    return cls(**kwargs)
