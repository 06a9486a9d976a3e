"""``NamedEnum``: a string-valued enum that prints, formats and compares as its value, so the
types replace the strings without changing a log row, a message or a YAML file."""
from __future__ import annotations

import enum


class NamedEnum(str, enum.Enum):
    def __str__(self) -> str:
        return self.value

    def __format__(self, spec: str) -> str:
        return format(self.value, spec)
