"""RC input as ArduPilot sees it: a (simulated) receiver plus MAVLink overrides.

Override rules (REFERENCE.md section 1): channels 1-8, 0 releases to the radio and 65535
leaves the channel alone; channels 9-18, 0 and 65535 leave alone and 65534 releases; any
other value overrides.  Each overridden channel times out after RC_OVERRIDE_TIME (0
disables overrides, -1 never times out).  Time is passed in (sim seconds).
"""
from __future__ import annotations

N_CHANNELS = 18
RELEASE_LOW = 0
IGNORE = 65535
RELEASE_HIGH = 65534


class RcInput:
    def __init__(self, n_channels: int = N_CHANNELS, neutral_pwm: int = 1500):
        self.receiver: list[int] = [neutral_pwm] * n_channels
        self.receiver_present = True
        self._override: list[int | None] = [None] * n_channels
        self._override_t: list[float] = [0.0] * n_channels
        self.last_input_s: float | None = None   # last new RC input (receiver frame or override)

    def receiver_frame(self, now_s: float) -> None:
        """A frame from the receiver arrived (the simulated one sends every loop while present)."""
        self.last_input_s = now_s

    def apply_override(self, values: list[int], now_s: float, override_time_s: float) -> bool:
        """Apply one RC_CHANNELS_OVERRIDE (values for channels 1..18). True if any channel changed state."""
        if override_time_s == 0.0:
            return False
        touched = False
        for i, v in enumerate(values[:len(self._override)]):
            ch = i + 1
            if ch <= 8:
                if v == IGNORE:
                    continue
                if v == RELEASE_LOW:
                    self._override[i] = None
                    touched = True
                    continue
            else:
                if v in (RELEASE_LOW, IGNORE):
                    continue
                if v == RELEASE_HIGH:
                    self._override[i] = None
                    touched = True
                    continue
            self._override[i] = int(v)
            self._override_t[i] = now_s
            touched = True
        if touched:
            self.last_input_s = now_s
        return touched

    def clear_overrides(self) -> None:
        self._override = [None] * len(self._override)

    def expire(self, now_s: float, override_time_s: float) -> None:
        if override_time_s < 0.0:
            return
        for i, v in enumerate(self._override):
            if v is not None and (override_time_s == 0.0 or now_s - self._override_t[i] > override_time_s):
                self._override[i] = None

    def overridden(self, channel: int) -> bool:
        return self._override[channel - 1] is not None

    def any_override(self) -> bool:
        return any(v is not None for v in self._override)

    def value(self, channel: int) -> int | None:
        """Effective PWM of a 1-based channel; None when neither override nor receiver gives one."""
        ov = self._override[channel - 1]
        if ov is not None:
            return ov
        return self.receiver[channel - 1] if self.receiver_present else None

    def values(self) -> list[int | None]:
        return [self.value(ch) for ch in range(1, len(self._override) + 1)]
