"""A process's console (its stdout, or any text stream of it) read by a thread as it prints, so
that a test sends its next command once the output it waits for is there, not after a fixed
sleep that a busy machine outlasts (MAVProxy headless: ``tests/sitl/test_ground_stations.py``)."""
from __future__ import annotations

import re
import subprocess
import threading
import time


class Console:
    def __init__(self, proc: subprocess.Popen, stream=None):
        self.proc, self.stream, self.lines = proc, stream if stream is not None else proc.stdout, []
        self._changed = threading.Condition()
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        for line in self.stream:
            with self._changed:
                self.lines.append(line.rstrip("\n"))
                self._changed.notify_all()

    @property
    def text(self) -> str:
        """Every line so far, each ending in a newline."""
        with self._changed:
            return "".join(line + "\n" for line in self.lines)

    def wait_for(self, pattern: str, since: int = 0, timeout_s: float = 30.0) -> re.Match | None:
        """The first match of ``pattern`` in a line printed after the first ``since`` lines; None
        once ``timeout_s`` passed or the stream ended without one (the test's assertions say what
        was missing)."""
        deadline = time.monotonic() + timeout_s
        with self._changed:
            while True:
                for line in self.lines[since:]:
                    if m := re.search(pattern, line):
                        return m
                left = deadline - time.monotonic()
                if left <= 0 or not self._reader.is_alive():
                    return None
                self._changed.wait(min(left, 0.2))

    def send(self, cmd: str) -> int:
        """``cmd`` on the process's stdin; how many lines were printed before it (``wait_for``'s ``since``)."""
        with self._changed:
            n = len(self.lines)
        self.proc.stdin.write(cmd + "\n")
        self.proc.stdin.flush()
        return n

    def end_input(self, timeout_s: float = 20.0) -> str:
        """Closes stdin (MAVProxy ends there: it has no ``exit`` command), waits for the process
        and the last of its output; the whole text."""
        self.proc.stdin.close()
        self.proc.wait(timeout=timeout_s)
        self._reader.join(timeout_s)
        return self.text
