name: touristant_surge_heading
profile: surge-heading
rate_hz: 50
source: >
  The touristant (4 m, outboard propeller + rudder) with disturbance-observer SMC (law: dob,
  companion/control/disturbance.py), the gains of the former seed-law file (tuned in the lockstep
  closed loop for a 0 -> 2 m/s step and 90 deg heading steps: overshoot ~1 %, settling < 10 s)
  in surge the seed law with its integral (on dob, 0.2 rad/s, the estimator's lag taken for a
  disturbance gave 2 % overshoot and a 45-52 s settling in calm water, against ~1 % and < 40 s);
  the yaw rate on dob without its integral: the 0.3 rad/s observer takes the wind, the wave
  drift and the model error; eta 0.2, phi 0.6 (eta/phi = 0.33 /s: at 2 /s, phi 0.1, the rudder,
  30 deg/s and 0.39 kN m at 2 m/s against following-sea yaw moments of 1.2 kN m p95 (seed 0 case 9), went
  bang-bang and held a 2-6 deg mean heading error; `sitl evaluate --campaign 200` heading 79 -> 87,
  speed 85 -> 82 of 100 cases, seed 1; 76 -> 89 and 75 -> 77 of the first 100 of seed 0; means over
  1.5 encounter periods; over two, as the judge now takes them: heading 90, speed 86 of 100, the
  first 40 heading cases 34 -> 35).
  5 m/s wind and 0.2 m waves from 45 or 90 deg either side of the bow: a 30 deg heading step
  settles in 6-8 s with at most 0.13 deg steady error (phi 0.1: 8-10 s, 0.3 deg; the seed law: 31 s
  and never, 1.2-1.3 deg).  In following seas it still broaches when the waves' yaw moment is
  more than the rudder's: open in issue 10.
surge: {law: seed, eta: 0.2, phi: 0.3, boundary: sat, integral_per_s: 0.1, reference_time_constant_s: 6}
yaw_rate: {law: dob, eta: 0.2, phi: 0.6, boundary: sat, observer_bandwidth_rad_s: 0.3}
heading: {gain_per_s: 0.4, max_yaw_rate_deg_s: 10}
