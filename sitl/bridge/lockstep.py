"""Which servo frame advances the plant (ArduPilot's JSON readme: "The frame_count will increment
for each output frame ... used to detect lost or duplicate frames. This count will be reset
when SITL is re-started allowing the physics backend to reset the vehicle. If no input data is
received ... ArduPilot will re-send the output frame without incrementing the counter").

The firmware blocks on our reply and advances its clock by the difference of our timestamps,
so exactly one reply goes back per frame:
- the next count (or the first frame): step the plant by 1 / frame_rate, reply;
- a repeat of the last count: the firmware re-sends when it has waited (1 s in SIM_JSON.cpp)
  without a reply; the plant does NOT step again (a repeat is not new time), but the last
  state is sent again: if our reply was lost, dropping the repeat would stall the lockstep;
- a jump ahead (frames lost on the way): step once, count the gap (the firmware's clock moves
  by our timestamps, not by its frame count, so one step keeps both clocks together);
- a count below the last one, or a new peer starting again at 0: the firmware restarted:
  reset the plant to its start, then step.
"""
from __future__ import annotations

import enum
from dataclasses import dataclass


class FrameAction(enum.Enum):
    STEP = "step"
    REPEAT = "repeat"
    RESET = "reset"


@dataclass(frozen=True)
class Verdict:
    action: FrameAction
    lost_frames: int = 0      # frames missing before this one (0 unless counts jumped)
    reason: str = ""
    first: bool = False       # the first frame this bridge has seen


class Lockstep:
    def __init__(self) -> None:
        self.last_count: int | None = None
        self.peer = None
        self.frames = self.repeats = self.resets = self.lost = 0

    def classify(self, frame_count: int, peer) -> Verdict:
        last, self.last_count = self.last_count, frame_count
        new_peer, self.peer = (self.peer is not None and peer != self.peer), peer
        if last is None:
            self.frames += 1
            return Verdict(FrameAction.STEP, reason="first frame", first=True)
        if frame_count < last or (new_peer and frame_count == 0):
            self.resets += 1
            self.frames += 1
            why = (f"frame_count went back from {last} to {frame_count}" if frame_count < last
                   else f"a new firmware at {peer} started at frame 0")
            return Verdict(FrameAction.RESET, reason=why)
        if frame_count == last:
            self.repeats += 1
            return Verdict(FrameAction.REPEAT, reason=f"frame {frame_count} again")
        self.frames += 1
        gap = frame_count - last - 1
        self.lost += gap
        return Verdict(FrameAction.STEP, lost_frames=gap, reason=f"{gap} frames lost before {frame_count}" if gap else "")
