"""The one-line status on stderr (``--status``): at most twice a second of wall time."""
from __future__ import annotations

import math
import sys


def line(rec, profile: str, manual_mode: int) -> str:
    nav, sp, pwm, now = rec.nav, rec.setpoint, rec.pwm, rec.t_s
    mode = "MANUAL" if rec.mode == manual_mode else str(rec.mode)
    text = (f"\r{profile} {mode} {'ARMED' if rec.armed else 'disarmed'} {rec.safety:<8} "
            f"hb {rec.heartbeat_age_s:4.1f}s att {nav.attitude_age_s(now):4.2f}s "
            f"pos {nav.position_age_s(now):4.2f}s | u {nav.surge_m_s:5.2f} m/s hdg {math.degrees(nav.heading_rad):6.1f} ")
    if sp is not None and sp.surge_m_s is not None:
        text += f"sp {sp.surge_m_s:4.2f} "
    if sp is not None and sp.heading_rad is not None:
        text += f"hdg_sp {math.degrees(sp.heading_rad):6.1f} "
    if pwm:
        text += "pwm " + " ".join(f"{p:4.0f}" for p in pwm)
    return text[:160].ljust(160)


class StatusLine:
    def __init__(self, clock, out=None):
        self.clock, self.out = clock, out or sys.stderr
        self._last = 0.0

    def show(self, rec, profile: str, manual_mode: int) -> None:
        wall = self.clock.wall()
        if wall - self._last < 0.5:
            return
        self._last = wall
        self.out.write(line(rec, profile, manual_mode))
        self.out.flush()

    def end(self) -> None:
        self.out.write("\n")
