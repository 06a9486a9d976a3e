"""Downloading the autopilot's mission: MISSION_REQUEST_LIST -> MISSION_COUNT -> MISSION_REQUEST_INT
-> MISSION_ITEM_INT ... -> MISSION_ACK.  A pure state machine: fed messages and time, it says what
to send; the runtime does the I/O (``runtime.operator``).

Timeouts and retries as ground stations do it (QGroundControl: 1.5 s per request, 5 retries;
MAVProxy: 1 s): a request not answered within ``timeout_s`` is sent again, at most ``retries``
times, then the download fails and says why.  ArduPilot keeps home as seq 0 and always counts it.
"""
from __future__ import annotations

from dataclasses import dataclass, replace

from companion.names import NamedEnum

MAV_MISSION_ACCEPTED = 0
MAV_MISSION_TYPE_MISSION = 0


class Phase(NamedEnum):
    IDLE = "IDLE"
    WAIT_COUNT = "WAIT_COUNT"
    WAIT_ITEM = "WAIT_ITEM"
    DONE = "DONE"
    FAILED = "FAILED"


@dataclass(frozen=True)
class Item:
    """One MISSION_ITEM_INT, as the autopilot stores it (x, y in degE7)."""
    seq: int
    frame: int
    command: int
    current: int
    autocontinue: int
    param1: float
    param2: float
    param3: float
    param4: float
    x: int
    y: int
    z: float


@dataclass(frozen=True)
class RequestList:
    pass


@dataclass(frozen=True)
class RequestItem:
    seq: int


@dataclass(frozen=True)
class Ack:
    result: int = MAV_MISSION_ACCEPTED


@dataclass(frozen=True)
class Download:
    phase: Phase = Phase.IDLE
    count: int = 0
    items: tuple[Item, ...] = ()
    deadline_s: float = 0.0
    tries: int = 0
    error: str = ""
    timeout_s: float = 1.5
    retries: int = 5

    @property
    def next_seq(self) -> int:
        return len(self.items)

    @property
    def busy(self) -> bool:
        return self.phase in (Phase.WAIT_COUNT, Phase.WAIT_ITEM)


def start(d: Download, now_s: float) -> tuple[Download, list]:
    return (replace(d, phase=Phase.WAIT_COUNT, count=0, items=(), deadline_s=now_s + d.timeout_s, tries=0,
                    error=""), [RequestList()])


def _ask_next(d: Download, now_s: float) -> tuple[Download, list]:
    if d.next_seq >= d.count:
        return replace(d, phase=Phase.DONE), [Ack()]
    return replace(d, phase=Phase.WAIT_ITEM, deadline_s=now_s + d.timeout_s, tries=0), [RequestItem(d.next_seq)]


def on_count(d: Download, count: int, mission_type: int, now_s: float) -> tuple[Download, list]:
    if d.phase != Phase.WAIT_COUNT or mission_type != MAV_MISSION_TYPE_MISSION:
        return d, []
    return _ask_next(replace(d, count=count, items=()), now_s)


def on_item(d: Download, item: Item, mission_type: int, now_s: float) -> tuple[Download, list]:
    """An item that is not the one asked for (a repeat after a retry) is ignored."""
    if d.phase != Phase.WAIT_ITEM or mission_type != MAV_MISSION_TYPE_MISSION or item.seq != d.next_seq:
        return d, []
    return _ask_next(replace(d, items=d.items + (item,)), now_s)


def on_ack(d: Download, result: int, mission_type: int) -> tuple[Download, list]:
    """A MISSION_ACK while we wait is the autopilot giving up on our download (an error)."""
    if not d.busy or mission_type != MAV_MISSION_TYPE_MISSION or result == MAV_MISSION_ACCEPTED:
        return d, []
    return replace(d, phase=Phase.FAILED, error=f"the autopilot refused the download (MISSION_ACK {result})"), []


def on_time(d: Download, now_s: float) -> tuple[Download, list]:
    if not d.busy or now_s < d.deadline_s:
        return d, []
    if d.tries >= d.retries:
        what = "MISSION_COUNT" if d.phase == Phase.WAIT_COUNT else f"mission item {d.next_seq} of {d.count}"
        return replace(d, phase=Phase.FAILED, error=f"no {what} after {d.retries + 1} requests "
                                                     f"{d.timeout_s:g} s apart"), []
    again = RequestList() if d.phase == Phase.WAIT_COUNT else RequestItem(d.next_seq)
    return replace(d, deadline_s=now_s + d.timeout_s, tries=d.tries + 1), [again]
