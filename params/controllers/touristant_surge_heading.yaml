name: touristant_surge_heading
profile: surge-heading
rate_hz: 50
source: >
  The touristant (4 m, outboard propeller + rudder) with disturbance-observer SMC (law: dob,
  companion/control/disturbance.py), the gains of the former seed-law file (tuned in the lockstep
  closed loop for a 0 -> 2 m/s step and 90 deg heading steps: overshoot ~1 %, settling < 10 s)
  in surge the seed law with its integral (on dob, 0.2 rad/s, the estimator's lag taken for a
  disturbance gave 2 % overshoot and a 45-52 s settling in calm water, against ~1 % and < 40 s);
  the yaw rate on dob without its integral: the 0.5 rad/s observer takes the wind, the wave
  drift and the model error.  5 m/s wind and 0.2 m waves from 45 or 90 deg off the bow:
  a 30 deg heading step now settles in 9-10 s with 0.2 deg steady error (the seed law: 31 s and
  never, 1.2-1.3 deg).  In following seas it still broaches (rudder bang-bang, heading +-40 deg):
  open in issue 10.
surge: {law: seed, eta: 0.2, phi: 0.3, boundary: sat, integral_per_s: 0.1, reference_time_constant_s: 6}
yaw_rate: {law: dob, eta: 0.2, phi: 0.1, boundary: sat, observer_bandwidth_rad_s: 0.5}
heading: {gain_per_s: 0.4, max_yaw_rate_deg_s: 10}
