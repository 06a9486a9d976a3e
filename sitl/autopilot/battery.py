"""The simulated battery: current from the thrusters' outputs, sag, consumption, remaining share."""
from __future__ import annotations

from dataclasses import dataclass

IDLE_CURRENT_A = 0.5
FULL_THRUST_POWER_W = 300.0   # per thruster at full thrust (a T200 at 16 V)
SAG_V_PER_A = 0.02


@dataclass
class Battery:
    max_thrust_n: tuple[float, ...]   # per actuator; 0 for what is not a thruster
    current_a: float = 0.0
    consumed_mah: float = 0.0

    def step(self, actuator_outputs, nominal_v: float, dt_s: float) -> None:
        # electrical power ~ (thrust / max)^1.5
        volts = max(1.0, nominal_v)
        power = sum(FULL_THRUST_POWER_W * (abs(x) / m) ** 1.5
                    for x, m in zip(actuator_outputs, self.max_thrust_n) if m > 0)
        self.current_a = IDLE_CURRENT_A + power / volts
        self.consumed_mah += self.current_a * dt_s / 3.6

    def voltage(self, nominal_v: float) -> float:
        # simple sag: 0.02 V per amp drawn
        return max(0.0, nominal_v - SAG_V_PER_A * self.current_a)

    def remaining_pct(self, capacity_mah: float) -> int:
        return int(max(0.0, min(100.0, 100.0 * (1.0 - self.consumed_mah / capacity_mah)))) if capacity_mah > 0 else -1
