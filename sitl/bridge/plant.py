"""Our plant behind the firmware's servo outputs, and what the firmware's sensors see of it.

Each actuator reads the SERVOn of its ``servo_channel`` (default: its position + 1), the same
wiring ``sitl run`` uses; ``params/firmware/<vehicle>.parm`` gives that SERVOn the actuator's
``servo_function`` (``servo_map`` is the one place both come from).  An output without pulses
(0 us: disarmed with no PWM, or an unassigned output) is neutral.

The IMU: gyro = body rates from the Euler rates (the plant has roll and heading, no pitch);
accel_body = specific force R^T (a_ned - g_ned), a_ned the change of the NED velocity over the
step (so the firmware integrating it gets the plant's velocity back), g_ned = (0, 0, +g): at
rest (0, 0, -g), what an accelerometer lying level reads.
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from companion.config.vehicle import Vehicle
from companion.thruster_data import PWM_NEUTRAL_US
from sitl.autopilot.params import actuator_channels
from sitl.bridge.protocol import BodyState
from sitl.environment import EnvironmentConfig
from sitl.vessel import Vessel

GRAVITY_M_S2 = 9.80665   # ArduPilot's GRAVITY_MSS

FUNCTION_NAMES = {26: "GroundSteering", 70: "Throttle", 73: "ThrottleLeft", 74: "ThrottleRight",
                  **{33 + i: f"Motor{i + 1}" for i in range(8)}, **{51 + i: f"RCIN{i + 1}" for i in range(16)}}


@dataclass(frozen=True)
class ServoLink:
    actuator: str
    channel: int        # SERVOn, 1-based
    function: int       # SERVOn_FUNCTION the firmware must have

    def describe(self) -> str:
        name = FUNCTION_NAMES.get(self.function, f"function {self.function}")
        return f"SERVO{self.channel} ({self.function} {name}) -> {self.actuator}"


def servo_map(vehicle: Vehicle) -> tuple[ServoLink, ...]:
    return tuple(ServoLink(a.name, ch, a.servo_function)
                 for a, ch in zip(vehicle.actuators, actuator_channels(vehicle)))


def _wrap_pi(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


class BridgePlant:
    def __init__(self, vehicle: Vehicle, environment: EnvironmentConfig | None = None, seed: int = 0):
        self.vehicle, self.environment, self.seed = vehicle, environment or EnvironmentConfig(), seed
        self.links = servo_map(vehicle)
        self.vessel: Vessel | None = None
        self.time_s = 0.0
        self.steps = 0
        self.last_pwm_us: tuple[float, ...] = tuple(PWM_NEUTRAL_US for _ in self.links)
        self._accel_ned = (0.0, 0.0, 0.0)

    def reset(self) -> None:
        """Back to the start: at rest at home, heading north, the same sea (same seed)."""
        self.vessel = None
        self.time_s = 0.0
        self.steps = 0
        self._accel_ned = (0.0, 0.0, 0.0)

    def _vessel_for(self, dt_s: float) -> Vessel:
        v = self.vessel
        if v is None:
            self.vessel = Vessel(self.vehicle, self.environment, dt_s=dt_s, seed=self.seed)
        elif abs(v.dt_s - dt_s) > 1e-12:   # the firmware changed SIM_RATE_HZ: same state, new step
            outputs = list(v.actuator_outputs)
            self.vessel = Vessel(self.vehicle, self.environment, dt_s=dt_s, seed=self.seed)
            self.vessel.reset(state=v.state)
            self.vessel.actuator_outputs = outputs
        return self.vessel

    def actuator_pwm(self, servo_pwm_us: Sequence[int]) -> tuple[float, ...]:
        out = []
        for link in self.links:
            pwm = servo_pwm_us[link.channel - 1] if link.channel <= len(servo_pwm_us) else 0
            out.append(float(pwm) if pwm else PWM_NEUTRAL_US)
        return tuple(out)

    def velocity_ned(self) -> tuple[float, float, float]:
        x = self.vessel.state if self.vessel is not None else None
        if x is None:
            return 0.0, 0.0, 0.0
        c, s = math.cos(x[2]), math.sin(x[2])
        return c * x[4] - s * x[5], s * x[4] + c * x[5], 0.0

    def step(self, servo_pwm_us: Sequence[int], dt_s: float) -> BodyState:
        vessel = self._vessel_for(dt_s)
        v0 = self.velocity_ned()
        self.last_pwm_us = self.actuator_pwm(servo_pwm_us)
        vessel.step(self.last_pwm_us)
        v1 = self.velocity_ned()
        self._accel_ned = tuple((b - a) / dt_s for a, b in zip(v0, v1))
        self.steps += 1
        self.time_s += dt_s
        return self.body_state()

    def body_state(self) -> BodyState:
        x = self.vessel.state if self.vessel is not None else [0.0] * 8
        psi, phi, r, p = x[2], x[3], x[6], x[7]
        cphi, sphi, cpsi, spsi = math.cos(phi), math.sin(phi), math.cos(psi), math.sin(psi)
        an, ae, ad = self._accel_ned
        fn, fe, fd = an, ae, ad - GRAVITY_M_S2          # specific force, NED
        bx, by = cpsi * fn + spsi * fe, -spsi * fn + cpsi * fe   # Rz(psi)^T
        accel_body = (bx, cphi * by + sphi * fd, -sphi * by + cphi * fd)   # Rx(phi)^T
        gyro = (p, sphi * r, cphi * r)   # Euler rates (phi_dot = p, psi_dot = r, theta = 0) -> body
        return BodyState(self.time_s, gyro, accel_body, (x[0], x[1], 0.0), self.velocity_ned(),
                         (_wrap_pi(phi), 0.0, _wrap_pi(psi)))

    def truth(self) -> dict[str, float]:
        """The plant's state in the units a log wants (heading in degrees 0..360)."""
        x = self.vessel.state if self.vessel is not None else [0.0] * 8
        vn, ve, _ = self.velocity_ned()
        return {"time_s": self.time_s, "north_m": x[0], "east_m": x[1], "heading_deg": math.degrees(x[2]) % 360.0,
                "surge_m_s": x[4], "sway_m_s": x[5], "yaw_rate_deg_s": math.degrees(x[6]),
                "ground_speed_m_s": math.hypot(vn, ve)}
