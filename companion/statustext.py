"""STATUSTEXT for texts longer than one frame: MAVLink 2 chunking.  Pure.

MAVLink's STATUSTEXT carries 50 characters.  A longer text goes as several frames with the same
non-zero ``id`` and ``chunk_seq`` 0, 1, 2 ...; a receiver knows the text is whole when a chunk is
shorter than 50 characters (NUL-terminated), so a text whose length is a multiple of 50 ends with
one empty chunk.  A text that fits keeps ``id`` 0, as every single-frame STATUSTEXT has.
"""
from __future__ import annotations

from dataclasses import dataclass

CHUNK_CHARS = 50
MAX_CHUNKS = 8   # 400 characters: a line a ground station can still show; longer is cut with "..."


@dataclass(frozen=True)
class Chunk:
    text: bytes      # up to 50 bytes; a shorter one is the last (the encoder pads it with NULs)
    id: int          # 0 for a single-frame text
    chunk_seq: int


def chunks(text: str, text_id: int) -> list[Chunk]:
    """The frames of ``text``; ``text_id`` (1 .. 65535) names a multi-frame text."""
    data = text.encode("utf-8", "replace")
    if len(data) <= CHUNK_CHARS:
        return [Chunk(data, 0, 0)]
    limit = CHUNK_CHARS * MAX_CHUNKS - 1
    if len(data) > limit:
        data = data[:limit - 3] + b"..."
    parts = [data[i:i + CHUNK_CHARS] for i in range(0, len(data), CHUNK_CHARS)]
    if len(parts[-1]) == CHUNK_CHARS:
        parts.append(b"")   # the NUL that says "this is the end"
    return [Chunk(p, text_id, i) for i, p in enumerate(parts)]


def next_id(previous: int) -> int:
    """Ids run 1 .. 65535 and wrap (0 means "single frame")."""
    return previous % 65535 + 1


class Reassembly:
    """The receiving side (for tests and for logs): chunks in, whole texts out."""

    def __init__(self):
        self._parts: dict[tuple[int, int], dict[int, bytes]] = {}

    def add(self, source: int, text_id: int, chunk_seq: int, text: bytes) -> str | None:
        raw = text.split(b"\0", 1)[0]
        if text_id == 0:
            return raw.decode("utf-8", "replace")
        parts = self._parts.setdefault((source, text_id), {})
        parts[chunk_seq] = raw
        if len(raw) < CHUNK_CHARS and all(i in parts for i in range(chunk_seq)):
            del self._parts[(source, text_id)]
            return b"".join(parts[i] for i in range(chunk_seq + 1)).decode("utf-8", "replace")
        return None
