"""What the ``companion`` command checks before it opens anything: argparse types that turn a
wrong value into one line naming the value, what is allowed and how to fix it, and the exit
statuses every subcommand uses.

Exit statuses: 0 done, 2 a usage error (a wrong option, file or pair of files; nothing was
opened), 3 refused before arming (the autopilot's set-up or link would make the run unsafe or
its commands would be dropped), 4 aborted after the start (a fault during step tests, an
unexpected error while driving; the outputs were released first).
"""
from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

EXIT_USAGE, EXIT_REFUSED, EXIT_ABORTED = 2, 3, 4

RATE_RANGE_HZ = (10.0, 200.0)
SPEEDUP_RANGE = (0.1, 100.0)
# ArduPilot's RC_OVERRIDE_TIME: how long the last override holds after the companion goes silent
MAX_OVERRIDE_TIME_S = 1.0

CONNECT_FORMS = ("/dev/ttyACM0,115200", "serial:/dev/ttyAMA0:921600", "udpin:0.0.0.0:14550", "udpout:HOST:PORT",
                 "tcp:HOST:PORT")


class UsageError(Exception):
    """A wrong option or file found after argparse: exit 2 with this one line."""


class OneLineParser(argparse.ArgumentParser):
    """argparse, but a usage error is one line (the problem and where to look), exit 2."""

    def error(self, message: str):
        sys.stderr.write(f"{self.prog}: {message} (see {self.prog} --help)\n")
        sys.exit(EXIT_USAGE)


def _number(text: str, what: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number; {what}") from None
    if value != value:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number; {what}")
    return value


def rate_hz(text: str) -> float:
    lo, hi = RATE_RANGE_HZ
    value = _number(text, f"allowed {lo:g} .. {hi:g} Hz")
    if not lo <= value <= hi:
        raise argparse.ArgumentTypeError(f"{text} Hz is out of range; allowed {lo:g} .. {hi:g} Hz")
    return value


def speedup(text: str) -> float:
    lo, hi = SPEEDUP_RANGE
    value = _number(text, f"allowed {lo:g} .. {hi:g} (times real time)")
    if not lo <= value <= hi:
        raise argparse.ArgumentTypeError(f"{text} is out of range; allowed {lo:g} .. {hi:g} (times real time)")
    return value


def positive_seconds(text: str) -> float:
    value = _number(text, "a duration in seconds, > 0 and < 1e7")
    if not 0.0 < value < 1e7:
        raise argparse.ArgumentTypeError(f"{text} s is out of range: a duration in seconds, > 0 and < 1e7")
    return value


def overrun_periods(text: str) -> float:
    """``--overrun-periods``: argparse checks the range, so a bad value stops before anything opens."""
    value = _number(text, "allowed 1 .. 100")
    if not 1.0 <= value <= 100.0:
        raise argparse.ArgumentTypeError(f"{text}: allowed 1 .. 100")
    return value


def sysid(text: str) -> int:
    if not text.isdigit() or not 1 <= int(text) <= 255:
        raise argparse.ArgumentTypeError(f"{text!r}: a MAVLink system id is a whole number in 1 .. 255")
    return int(text)


def compid(text: str) -> int:
    if not text.isdigit() or not 1 <= int(text) <= 255:
        raise argparse.ArgumentTypeError(f"{text!r}: a MAVLink component id is a whole number in 1 .. 255")
    return int(text)


def rc_channel(text: str) -> int:
    if not text.isdigit() or not 1 <= int(text) <= 18:
        raise argparse.ArgumentTypeError(f"{text!r}: an RC channel is a whole number in 1 .. 18")
    return int(text)


_HOST_PORT = re.compile(r"^(?P<host>[^:\s]*):(?P<port>\d{1,5})$")


def connect_url(text: str) -> str:
    """A link URL the companion can open: one of ``CONNECT_FORMS`` (and pymavlink's tcpin:/udp:)."""
    forms = ", ".join(CONNECT_FORMS)
    scheme, sep, rest = text.partition(":")
    if text.startswith("/dev/") or (sep == "" and "," in text):
        dev, comma, baud = text.partition(",")
        if comma and not baud.isdigit():
            raise argparse.ArgumentTypeError(f"{text!r}: the baud rate after ',' must be a whole number, "
                                             f"e.g. /dev/ttyACM0,115200")
        return text
    if scheme == "serial":
        dev, _, baud = rest.rpartition(":")
        if not dev or not baud.isdigit():
            raise argparse.ArgumentTypeError(f"{text!r}: expected serial:DEVICE:BAUD, e.g. serial:/dev/ttyAMA0:921600")
        return text
    if scheme in ("udpin", "udpout", "udp", "tcp", "tcpin"):
        m = _HOST_PORT.match(rest)
        if not m or not 0 <= int(m.group("port")) <= 65535 or (not m.group("host") and scheme not in ("udpin", "udp", "tcpin")):
            raise argparse.ArgumentTypeError(f"{text!r}: expected {scheme}:HOST:PORT with a port in 0 .. 65535, "
                                             f"e.g. {scheme}:127.0.0.1:5760")
        return text
    if sep == "":
        raise argparse.ArgumentTypeError(f"{text!r} is not a link URL; allowed forms: {forms}")
    raise argparse.ArgumentTypeError(f"{text!r}: unknown scheme '{scheme}:'; allowed forms: {forms}")


def readable_file(text: str) -> str:
    p = Path(text)
    if not p.exists():
        raise argparse.ArgumentTypeError(f"{text}: no such file")
    if p.is_dir():
        raise argparse.ArgumentTypeError(f"{text} is a folder; give the file")
    try:
        with open(p, "rb") as f:
            f.read(1)
    except OSError as exc:
        raise argparse.ArgumentTypeError(f"{text}: cannot be read ({exc.strerror})") from None
    return text


def signing_key_file(text: str) -> str:
    readable_file(text)
    if not Path(text).read_bytes().strip():
        raise argparse.ArgumentTypeError(f"{text} is empty; it must hold the signing passphrase")
    return text


def gains(text: str) -> tuple[float, ...]:
    try:
        values = tuple(float(g) for g in text.split(","))
    except ValueError:
        values = ()
    if not values or not all(0.0 < g <= 1.0 for g in values):
        raise argparse.ArgumentTypeError(f"{text!r}: comma-separated input gains in 0 .. 1 (0 excluded), "
                                         f"e.g. 0.1641,0.3320,0.5")
    return values


def speeds(text: str) -> tuple[float, ...]:
    """``--speeds 1,2,3``: the speeds of interest in m/s, each in 0 .. 20."""
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        values = ()
    if not values or not all(0.0 < v <= 20.0 for v in values):
        raise argparse.ArgumentTypeError(f"{text!r}: comma-separated speeds in m/s, each in 0 .. 20 (0 excluded), "
                                         f"e.g. 1,2,3")
    return values


def positive_speed(text: str) -> float:
    value = _number(text, "a speed in m/s, in 0 .. 20 (0 excluded)")
    if not 0.0 < value <= 20.0:
        raise argparse.ArgumentTypeError(f"{text} m/s is out of range: allowed 0 .. 20 (0 excluded)")
    return value


def gain(text: str) -> float:
    value = _number(text, "an input gain in 0 .. 1 (0 excluded)")
    if not 0.0 < value <= 1.0:
        raise argparse.ArgumentTypeError(f"{text}: an input gain in 0 .. 1 (0 excluded)")
    return value
