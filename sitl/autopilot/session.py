"""Per-link state of the simulated autopilot: its streams, the parameter list being sent, a
mission upload in progress.  One ``LinkSession`` per link (``Autopilot.sessions``), instead of
attributes hung on the link objects."""
from __future__ import annotations

from dataclasses import dataclass, field

from sitl.autopilot.mission import UploadSession
from sitl.autopilot.streams import StreamSchedule


@dataclass
class LinkSession:
    streams: StreamSchedule
    param_queue: list[int] = field(default_factory=list)   # PARAM_REQUEST_LIST: indices still to send
    upload: UploadSession | None = None                    # MISSION_COUNT .. MISSION_ACK
