"""MAVLink 2 signing keys from a file: the SHA-256 of the passphrase it holds (MAVProxy's convention)."""
from __future__ import annotations

import hashlib
from pathlib import Path


def signing_key_from_file(path: str | Path) -> bytes:
    return hashlib.sha256(Path(path).read_bytes().strip()).digest()
