"""The autopilot's parameter table: typed like ArduPilot's, values sent C-cast (as floats).

Only what the simulated autopilot uses, plus what ground stations and the companion read.
A value set out of range is refused and the old value echoed, as the protocol requires.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from companion.config.vehicle import Vehicle
from sitl.autopilot.profiles import FIRMWARES, Firmware, Profile

INT8, INT16, INT32, REAL32 = 2, 4, 6, 9  # MAV_PARAM_TYPE
_INT_LIMITS = {INT8: (-128, 127), INT16: (-32768, 32767), INT32: (-2**31, 2**31 - 1)}
MAX_SERVO_CHANNELS = 16
MAX_RC_CHANNELS = 16


@dataclass
class Param:
    name: str
    value: float
    ptype: int
    lo: float
    hi: float


class ParamTable:
    def __init__(self):
        self._by_name: dict[str, Param] = {}
        self._order: list[str] = []

    def add(self, name: str, value: float, ptype: int = REAL32, lo: float = -math.inf, hi: float = math.inf) -> None:
        if len(name) > 16:
            raise ValueError(f"parameter name {name!r} longer than 16 characters")
        if ptype in _INT_LIMITS:
            lo, hi = max(lo, _INT_LIMITS[ptype][0]), min(hi, _INT_LIMITS[ptype][1])
        self._by_name[name] = Param(name, float(value), ptype, lo, hi)
        self._order.append(name)

    def __contains__(self, name: str) -> bool:
        return name in self._by_name

    def __len__(self) -> int:
        return len(self._order)

    def __getitem__(self, name: str) -> float:
        return self._by_name[name].value

    def get(self, name: str) -> Param | None:
        return self._by_name.get(name)

    def index_of(self, name: str) -> int:
        return self._order.index(name)

    def by_index(self, index: int) -> Param | None:
        return self._by_name[self._order[index]] if 0 <= index < len(self._order) else None

    def names(self) -> list[str]:
        return list(self._order)

    def set(self, name: str, value: float) -> bool:
        """C-cast decode (integers truncate toward zero); False when refused (unknown, NaN, range)."""
        p = self._by_name.get(name)
        if p is None or not math.isfinite(value):
            return False
        if p.ptype in _INT_LIMITS:
            value = float(math.trunc(value))
        if not (p.lo <= value <= p.hi):
            return False
        p.value = float(value)
        return True


def actuator_channels(vehicle: Vehicle) -> tuple[int, ...]:
    """The SERVOn each actuator is wired to in this SITL: its ``servo_channel``, else its position + 1
    (the companion does not rely on this: it finds each output by its function)."""
    return tuple(a.servo_channel or i + 1 for i, a in enumerate(vehicle.actuators))


def default_params(vehicle: Vehicle, profile: Profile, firmware: Firmware = FIRMWARES["bundled"]) -> ParamTable:
    t = ParamTable()
    t.add("SYSID_THISMAV", 1, INT16, 1, 255)
    t.add(firmware.gcs_sysid_param, 255, INT16, 1, 255)
    t.add("SCHED_LOOP_RATE", firmware.sched_loop_rate_hz, INT16, 50, 2000)
    t.add("FRAME_CLASS", 2 if profile.name == "rover" else 0, INT8, 0, 10)
    t.add("RC_OVERRIDE_TIME", 3.0, REAL32, -1.0, 120.0)
    t.add("RC_OPTIONS", 0, INT32, 0, 2**31 - 1)
    t.add("FS_ACTION", 2, INT8, 0, 6)
    t.add("FS_TIMEOUT", 1.5, REAL32, 1.0, 100.0)
    t.add("FS_THR_ENABLE", 1, INT8, 0, 2)
    t.add("FS_THR_VALUE", 910, INT16, 910, 1100)
    t.add("FS_GCS_ENABLE", 2 if profile.name == "sub" else 0, INT8, 0, 5)
    t.add("FS_GCS_TIMEOUT", 5.0, REAL32, 2.0, 120.0)
    if profile.name == "sub":
        t.add("FS_PILOT_INPUT", 2, INT8, 0, 2)
        t.add("FS_PILOT_TIMEOUT", 3.0, REAL32, 0.1, 3.0)
    t.add("ARMING_CHECK", 1, INT32, 0, 2**31 - 1)
    t.add("MODE_CH", 8, INT8, 0, 16)
    t.add("RCMAP_ROLL", 1, INT8, 1, 16)
    t.add("RCMAP_THROTTLE", 3, INT8, 1, 16)
    for n in range(1, MAX_RC_CHANNELS + 1):
        t.add(f"RC{n}_MIN", 1100, INT16, 800, 2200)
        t.add(f"RC{n}_MAX", 1900, INT16, 800, 2200)
        t.add(f"RC{n}_TRIM", 1500, INT16, 800, 2200)
        t.add(f"RC{n}_DZ", 30 if n in (1, 3) else 0, INT16, 0, 200)
        t.add(f"RC{n}_OPTION", 0, INT16, 0, 500)
    wired = dict(zip(actuator_channels(vehicle), vehicle.actuators))
    for n in range(1, MAX_SERVO_CHANNELS + 1):
        fn = wired[n].servo_function if n in wired else 0
        t.add(f"SERVO{n}_FUNCTION", fn, INT16, -1, 200)
        t.add(f"SERVO{n}_MIN", 1100, INT16, 800, 2200)
        t.add(f"SERVO{n}_MAX", 1900, INT16, 800, 2200)
        t.add(f"SERVO{n}_TRIM", 1500, INT16, 800, 2200)
        t.add(f"SERVO{n}_REVERSED", 0, INT8, 0, 1)
    t.add("BATT_MONITOR", 4, INT8, 0, 30)
    t.add("BATT_CAPACITY", 10000, INT32, 0, 10**6)
    t.add("BATT_ARM_VOLT", 0.0, REAL32, 0.0, 100.0)
    t.add("SIM_BATT_VOLTAGE", vehicle.battery.voltage_v, REAL32, 0.0, 100.0)
    t.add("SIM_GPS_DISABLE", 0, INT8, 0, 1)
    t.add("SIM_GPS_NUMSATS", 12, INT8, 0, 40)
    t.add("SIM_GPS_NOISE", 0.3, REAL32, 0.0, 100.0)   # m, 1 sigma horizontal
    t.add("SIM_GPS_VNOISE", 0.05, REAL32, 0.0, 10.0)  # m/s, 1 sigma
    t.add("SIM_GPS_HZ", 5, INT8, 1, 20)
    t.add("SIM_ATT_NOISE", 0.2, REAL32, 0.0, 10.0)   # deg, 1 sigma
    t.add("SIM_GYR_NOISE", 0.3, REAL32, 0.0, 30.0)   # deg/s, 1 sigma
    t.add("SIM_GYR_BIAS_Z", 0.0, REAL32, -10.0, 10.0)  # deg/s
    t.add("SIM_RC_FAIL", 0, INT8, 0, 1)   # 0 receiver on, 1 no pulses
    for ch in range(5, 9):  # the simulated transmitter's switches (e.g. a pilot takeover switch)
        t.add(f"SIM_RC{ch}", 1500, INT16, 900, 2100)
    return t
