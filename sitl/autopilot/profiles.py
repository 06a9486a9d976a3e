"""What distinguishes ArduPilot Rover (boat frame) from ArduSub on the wire (REFERENCE.md section 1)."""
from __future__ import annotations

from dataclasses import dataclass

MAV_TYPE_SURFACE_BOAT = 11
MAV_TYPE_SUBMARINE = 12

ROVER_MODES = {"MANUAL": 0, "ACRO": 1, "STEERING": 3, "HOLD": 4, "LOITER": 5, "FOLLOW": 6, "SIMPLE": 7,
               "DOCK": 8, "CIRCLE": 9, "AUTO": 10, "RTL": 11, "SMART_RTL": 12, "GUIDED": 15, "INITIALISING": 16}
SUB_MODES = {"STABILIZE": 0, "ACRO": 1, "ALT_HOLD": 2, "AUTO": 3, "GUIDED": 4, "CIRCLE": 7, "SURFACE": 9,
             "POSHOLD": 16, "MANUAL": 19, "MOTOR_DETECT": 20, "SURFTRAK": 21}

# MAV_MODE_FLAG bits
CUSTOM_MODE_ENABLED = 1
GUIDED_ENABLED = 8
STABILIZE_ENABLED = 16
MANUAL_INPUT_ENABLED = 64
SAFETY_ARMED = 128


@dataclass(frozen=True)
class Profile:
    name: str
    mav_type: int
    modes: dict[str, int]
    initial_mode: str
    manual_modes: frozenset[str]       # sticks reach the outputs
    autopilot_modes: frozenset[str]    # GUIDED_ENABLED in base_mode
    stabilized_modes: frozenset[str]

    def mode_name(self, number: int) -> str | None:
        for name, n in self.modes.items():
            if n == number:
                return name
        return None

    def base_mode(self, mode: str, armed: bool) -> int:
        flags = CUSTOM_MODE_ENABLED
        if mode in self.manual_modes:
            flags |= MANUAL_INPUT_ENABLED
        if mode in self.stabilized_modes:
            flags |= STABILIZE_ENABLED
        if mode in self.autopilot_modes:
            flags |= GUIDED_ENABLED
        if armed:
            flags |= SAFETY_ARMED
        return flags


ROVER = Profile("rover", MAV_TYPE_SURFACE_BOAT, ROVER_MODES, "MANUAL",
                manual_modes=frozenset({"MANUAL", "ACRO", "STEERING"}),
                autopilot_modes=frozenset({"AUTO", "GUIDED", "RTL", "SMART_RTL", "LOITER", "FOLLOW", "DOCK", "CIRCLE"}),
                stabilized_modes=frozenset({"ACRO", "STEERING"}))
SUB = Profile("sub", MAV_TYPE_SUBMARINE, SUB_MODES, "MANUAL",
              manual_modes=frozenset({"MANUAL", "STABILIZE", "ACRO", "ALT_HOLD"}),
              autopilot_modes=frozenset({"AUTO", "GUIDED", "CIRCLE", "POSHOLD", "SURFACE"}),
              stabilized_modes=frozenset({"STABILIZE", "ALT_HOLD", "POSHOLD"}))


def profile_for_frame(frame: str) -> Profile:
    return SUB if frame == "sub" else ROVER


@dataclass(frozen=True)
class Firmware:
    """What differs between ArduPilot releases that a companion meets (see ../shared/ardupilot/README.md).

    ``gcs_sysid_param``: SYSID_MYGCS up to 4.6, MAV_GCS_SYSID on master (4.7).
    ``sched_loop_rate_hz``: the main loop; a SET_MESSAGE_INTERVAL shorter than 1.25 loop
    periods is DENIED (ArduPilot's cap_message_interval: interval_ms * 800 < loop period us).
    ``ekf_gps_delay_s``: after the first 3D fix, the EKF keeps a constant position this long
    before it uses GPS (real Rover: "EKF3 IMU0 is using GPS" ~40 s after boot).
    """
    name: str
    gcs_sysid_param: str
    sched_loop_rate_hz: int
    ekf_gps_delay_s: float


FIRMWARES = {
    # this SITL's own behaviour so far: a 400 Hz loop serves the companion's 10-200 Hz rates,
    # and the EKF uses GPS at the first fix
    "bundled": Firmware("bundled", "SYSID_MYGCS", 400, 0.0),
    "4.6": Firmware("4.6", "SYSID_MYGCS", 50, 35.0),
    "4.7": Firmware("4.7", "MAV_GCS_SYSID", 50, 35.0),
}
