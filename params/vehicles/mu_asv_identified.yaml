# The mu_asv as seed 002 knows it: first-order lags identified from step tests, nothing else.
# Values: the simulated mu_asv's step tests identified with eqs. (7)-(8) (`sitl demo`), the
# averages over input gains 42/256, 85/256, 128/256 (Tables 2-4 report 1.928 / 10.28 s,
# 3.99 / 1.56 s, 3.33 / 1.70 s).
name: mu_asv_identified
description: mu_asv known only by its step responses (surge on the main thrusters, yaw on the bow thruster)
frame: boat
model: first_order
actuators:
  - {name: main_port, servo_function: 73}
  - {name: main_starboard, servo_function: 74}
  - {name: bow, servo_function: 54}
surge:
  e_positive_per_gain: 1.920
  tau_positive_s: 10.22
  e_negative_per_gain: 1.50
  tau_negative_s: 10.22
  pattern: [{actuator: main_port, weight: 1.0}, {actuator: main_starboard, weight: 1.0}]
yaw:
  e_positive_per_gain: 3.83
  tau_positive_s: 1.54
  e_negative_per_gain: 3.45
  tau_negative_s: 1.67
  pattern: [{actuator: bow, weight: 1.0}]
source: >
  E in m/s per unit input gain (surge) and rad/s per unit gain (yaw); a gain g drives the
  pattern's actuators at PWM 1500 + 400 g w.  Astern surge was not step-tested; its E is
  scaled by the T200's reverse/forward thrust ratio (0.78) as an estimate.
