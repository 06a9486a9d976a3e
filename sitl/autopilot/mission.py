"""Mission storage and the MAVLink mission protocol state, as ArduPilot keeps it (seq 0 = home)."""
from __future__ import annotations

from dataclasses import dataclass, replace

MAV_CMD_NAV_WAYPOINT = 16
MAV_FRAME_GLOBAL = 0
MAV_FRAME_GLOBAL_RELATIVE_ALT_INT = 6
MAV_MISSION_TYPE_MISSION = 0


@dataclass(frozen=True)
class MissionItem:
    seq: int
    frame: int
    command: int
    current: int
    autocontinue: int
    param1: float
    param2: float
    param3: float
    param4: float
    x: int  # lat * 1e7 (MISSION_ITEM_INT)
    y: int  # lon * 1e7
    z: float


class MissionStore:
    def __init__(self, home_lat_deg: float, home_lon_deg: float, home_alt_m: float):
        self.items: list[MissionItem] = []
        self.current_seq = 0
        self.set_home(home_lat_deg, home_lon_deg, home_alt_m)

    def set_home(self, lat: float, lon: float, alt: float) -> None:
        home = MissionItem(0, MAV_FRAME_GLOBAL, MAV_CMD_NAV_WAYPOINT, 0, 1, 0, 0, 0, 0,
                           int(round(lat * 1e7)), int(round(lon * 1e7)), alt)
        self.items = [home] + self.items[1:]

    @property
    def count(self) -> int:
        return len(self.items)

    def replace_all(self, uploaded: list[MissionItem]) -> None:
        """An upload's seq 0 is the ground station's home guess: ArduPilot keeps its own."""
        self.items = [self.items[0]] + [replace(it, seq=i + 1) for i, it in enumerate(uploaded[1:])]
        self.current_seq = min(self.current_seq, self.count - 1)

    def clear(self) -> None:
        self.items = self.items[:1]
        self.current_seq = 0

    def set_current(self, seq: int) -> bool:
        if 0 <= seq < self.count:
            self.current_seq = seq
            return True
        return False


@dataclass
class UploadSession:
    """One ground station's upload in progress (per link)."""
    count: int
    peer_sysid: int
    peer_compid: int
    received: list[MissionItem]
    last_activity_s: float

    @property
    def next_seq(self) -> int:
        return len(self.received)
