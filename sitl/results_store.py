"""An append-only JSON-lines store of finished chunks, so a killed driver resumes.

Line 1 is the header (what run this is: a rerun with another campaign in the same folder is
refused, not mixed); each further line is one finished chunk, ``{"keys": [...], "records":
[...]}``, written whole, flushed and fsync'ed before the next chunk is taken as done.  A driver
killed mid-write leaves at most one partial last line: it is dropped (and cut off the file) on
open, and that chunk runs again.  Records are keyed per case, so a resumed run may use another
chunk size or worker count.
"""
from __future__ import annotations

import json
import os
from pathlib import Path


class StoreMismatch(ValueError):
    """The folder holds the results of another run."""


class ResultsStore:
    def __init__(self, path: Path, header: dict):
        self.path = Path(path)
        self.header = header
        self.records: dict[tuple, dict] = {}     # case key -> record
        self.chunks_read = 0
        self.path.parent.mkdir(parents=True, exist_ok=True)
        if self.path.exists() and self.path.stat().st_size > 0:
            self._load()
        else:
            self.path.write_text(json.dumps(header) + "\n")

    def _load(self) -> None:
        raw = self.path.read_bytes()
        good = 0                                  # bytes up to the last whole line
        lines = raw.split(b"\n")
        for k, line in enumerate(lines[:-1]):     # the part after the last newline is partial
            try:
                doc = json.loads(line)
            except ValueError:
                break
            if k == 0:
                if doc != self.header:
                    raise StoreMismatch(f"{self.path} holds results of another run ({_describe(doc)}, this one is "
                                        f"{_describe(self.header)}): use another --out folder or delete that file")
            else:
                for key, rec in zip(doc["keys"], doc["records"]):
                    self.records[tuple(key)] = rec
                self.chunks_read += 1
            good += len(line) + 1
        if good == 0:                              # not even a header: start over
            self.path.write_text(json.dumps(self.header) + "\n")
        elif good < len(raw):
            with open(self.path, "r+b") as fh:
                fh.truncate(good)

    def append(self, keys: list, records: list[dict]) -> None:
        line = json.dumps({"keys": keys, "records": records}) + "\n"
        with open(self.path, "a") as fh:
            fh.write(line)
            fh.flush()
            os.fsync(fh.fileno())
        for key, rec in zip(keys, records):
            self.records[tuple(key)] = rec


def _describe(header: dict) -> str:
    return ", ".join(f"{k} {v}" for k, v in header.items() if k != "store")
