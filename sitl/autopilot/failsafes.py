"""ArduPilot's failsafes as this SITL simulates them: Rover's radio failsafe (RADIO_LOSS_S without
RC input or throttle under FS_THR_VALUE, then FS_TIMEOUT, then FS_ACTION), the GCS failsafe
(FS_GCS_ENABLE, FS_GCS_TIMEOUT) and ArduSub's pilot-input failsafe (FS_PILOT_INPUT)."""
from __future__ import annotations

from pymavlink.dialects.v20 import ardupilotmega as mavlink

RADIO_LOSS_S = 0.5


class Failsafes:
    """Mixed into ``Autopilot``: uses its params, rc, armed, profile, statustext, disarm, set_mode."""

    def _failsafes(self, now: float) -> None:
        p = self.params
        if self.profile.name == "rover" and p["FS_THR_ENABLE"]:
            thr = self.rc.value(int(p["RCMAP_THROTTLE"]))
            lost = (self.rc.last_input_s is None or now - self.rc.last_input_s > RADIO_LOSS_S
                    or (thr is not None and thr < p["FS_THR_VALUE"]))
            if lost and self.radio_lost_since is None:
                self.radio_lost_since = now
            elif not lost and self.radio_lost_since is not None:
                self.radio_lost_since = None
                if "radio" in self.failsafe:
                    self.failsafe.discard("radio")
                    self.statustext("Radio Failsafe Cleared")
            if (lost and self.armed and "radio" not in self.failsafe
                    and now - self.radio_lost_since >= p["FS_TIMEOUT"]):
                self.failsafe.add("radio")
                self._failsafe_action("Radio")
        gcs_enable = p["FS_GCS_ENABLE"]
        if gcs_enable and self.armed:
            stale = self.last_gcs_s is None or now - self.last_gcs_s > p["FS_GCS_TIMEOUT"]
            if stale and "gcs" not in self.failsafe:
                self.failsafe.add("gcs")
                if self.profile.name == "sub":
                    self.statustext("GCS Failsafe", mavlink.MAV_SEVERITY_WARNING)
                    if gcs_enable == 2:
                        self.disarm("GCS failsafe")
                else:
                    self._failsafe_action("GCS")
        if "gcs" in self.failsafe and self.last_gcs_s is not None and now - self.last_gcs_s <= p["FS_GCS_TIMEOUT"]:
            self.failsafe.discard("gcs")
            self.statustext("GCS Failsafe Cleared")
        if self.profile.name == "sub" and self.armed and p["FS_PILOT_INPUT"]:
            since = max(self.last_pilot_s or 0.0, self.armed_at_s)
            if now - since > p["FS_PILOT_TIMEOUT"] and "pilot" not in self.failsafe:
                self.failsafe.add("pilot")
                self.statustext("Lost manual control", mavlink.MAV_SEVERITY_CRITICAL)
                if p["FS_PILOT_INPUT"] == 2:
                    self.disarm("pilot input failsafe")
        if "pilot" in self.failsafe and (not self.armed or (self.last_pilot_s and now - self.last_pilot_s < 0.1)):
            self.failsafe.discard("pilot")

    def _failsafe_action(self, kind: str) -> None:
        action = int(self.params["FS_ACTION"])
        self.statustext(f"{kind} Failsafe", mavlink.MAV_SEVERITY_WARNING)
        if action == 0:
            return
        if action == 5 or action == 6:
            self.disarm(f"{kind} failsafe")
            return
        # 1 RTL, 2 Hold, 3 SmartRTL or RTL, 4 SmartRTL or Hold: this SITL holds in all of them
        self.set_mode("HOLD" if action in (2, 4) else "RTL")
