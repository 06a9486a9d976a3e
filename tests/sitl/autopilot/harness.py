"""In-process harness: real MAVLink bytes through a link's parser into the autopilot, sim time only."""
from __future__ import annotations

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from companion.config.vehicle import load_vehicle
from sitl.autopilot.core import Autopilot
from sitl.endpoints import Link


class CaptureLink(Link):
    def __init__(self):
        super().__init__("capture")
        self._rx = mavlink.MAVLink(None)
        self.received: list = []

    def write(self, data: bytes) -> None:
        self.received.extend(self._rx.parse_buffer(data) or [])

    def take(self, mtype: str | None = None) -> list:
        """Received messages (of one type), clearing what is returned."""
        keep, out = [], []
        for m in self.received:
            (out if mtype is None or m.get_type() == mtype else keep).append(m)
        self.received = keep
        return out


class Gcs:
    """Encodes messages as a ground station with the given ids and feeds them in as bytes."""

    def __init__(self, ap: Autopilot, link: CaptureLink, sysid: int = 255, compid: int = 190):
        self.ap, self.link = ap, link
        self.mav = mavlink.MAVLink(None, srcSystem=sysid, srcComponent=compid)

    def send(self, msg) -> None:
        for m in self.link.decode(msg.pack(self.mav)):
            self.ap.handle(self.link, m)

    def command(self, cmd: int, *params: float, target: int = 1):
        p = list(params) + [0.0] * (7 - len(params))
        self.link.take("COMMAND_ACK")
        self.send(self.mav.command_long_encode(target, 1, cmd, 0, *p))
        acks = self.link.take("COMMAND_ACK")
        return acks[-1] if acks else None

    def override(self, **channels: int) -> None:
        values = [65535] * 8 + [0] * 10
        for name, v in channels.items():
            values[int(name[2:]) - 1] = v
        self.send(self.mav.rc_channels_override_encode(1, 1, *values))


def make(vehicle: str = "mu_asv", **kw):
    ap = Autopilot(load_vehicle(vehicle), **kw)
    link = CaptureLink()
    ap.add_link(link)
    return ap, link, Gcs(ap, link)


def run(ap: Autopilot, seconds: float, every=None) -> None:
    """Advance sim time; ``every`` is called before each step (e.g. to keep overrides coming)."""
    for _ in range(int(round(seconds / ap.vessel.dt_s))):
        if every is not None:
            every()
        ap.step()


def ready_to_drive(vehicle: str = "mu_asv"):
    """Booted with a GPS fix, in MANUAL, armed."""
    ap, link, gcs = make(vehicle)
    run(ap, 1.0)
    ack = gcs.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    assert ack.result == mavlink.MAV_RESULT_ACCEPTED
    return ap, link, gcs
