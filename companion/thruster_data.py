"""Published thruster data (data only: the plant and the companion each build their own maps).

Blue Robotics T200 bollard thrust at 12 V (REFERENCE.md section 3) and the maxima at other
battery voltages.  The zero band 1464-1536 us is part of the measured table.
"""
from __future__ import annotations

T200_PWM_US = (1100.0, 1200.0, 1300.0, 1400.0, 1450.0, 1464.0, 1536.0, 1550.0, 1600.0, 1700.0, 1800.0, 1900.0)
T200_THRUST_KGF_12V = (-2.90, -1.95, -1.02, -0.32, -0.07, 0.0, 0.0, 0.07, 0.39, 1.28, 2.46, 3.71)

T200_MAX_VOLTAGE_V = (12.0, 14.0, 16.0, 18.0, 20.0)
T200_MAX_FORWARD_N = (36.4, 44.4, 51.4, 59.0, 65.9)
T200_MAX_REVERSE_N = (28.6, 34.5, 39.9, 45.0, 49.4)

PWM_NEUTRAL_US = 1500.0
PWM_MIN_US = 1100.0
PWM_MAX_US = 1900.0
PWM_HALF_RANGE_US = 400.0
