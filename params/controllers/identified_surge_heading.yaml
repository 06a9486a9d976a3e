name: identified_surge_heading
profile: surge-heading
rate_hz: 50
source: >
  Surge and yaw-rate SMC on seed 002's first-order models (rate_dot = (E g - rate) / tau) with
  the disturbance-observer law (law: dob, companion/control/disturbance.py): the model is
  evaluated on the reference, u_eq = (tau r_d_dot + r_d - tau d_hat) / E, so a wrong E scales the
  feed-forward but never feeds the measured rate back through 1/E (the seed law's u_eq =
  (rate + tau rate_d_dot) / E is positive feedback once E is underestimated: the 95-129 %
  overshoot and the spins of issue 11).  The observer takes what the linear model misses (the
  quadratic drag, the drive's lag, the wind).  On the mu_asv, 5 m/s wind and 0.2 m waves, with
  both E scaled by 0.5, 1 and 1.5 (lockstep, SITL sensor noise): 0.6 m/s step overshoot 25 / 5 /
  6 %, steady 0.5-0.9 %; 30 deg heading step overshoot 27 / 7 / 15 %, nothing runs away.  Surge
  eta/phi = 0.1 /s and a 10 s reference model (the identified tau is 10 s: a faster reference asks
  the feed-forward for what the model cannot promise), observer 0.1 rad/s; yaw eta/phi = 2 /s,
  observer 0.3 rad/s.
surge: {law: dob, eta: 0.02, phi: 0.2, boundary: sat, observer_bandwidth_rad_s: 0.1, reference_time_constant_s: 10, measurement_filter_s: 1.0}
yaw_rate: {law: dob, eta: 1.0, phi: 0.5, boundary: sat, observer_bandwidth_rad_s: 0.3}
heading: {gain_per_s: 0.5, max_yaw_rate_deg_s: 20}
