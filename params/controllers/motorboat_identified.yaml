name: motorboat_identified
profile: surge-heading
rate_hz: 50
source: >
  identified_surge_heading's loops (law: dob, the model evaluated on the reference, never on the
  measurement) with the surge timing of a light, fast rudder boat instead of the mu_asv's 10 s
  drive.  Surge: the reference model's time constant 2 s and the observer's bandwidth 0.5 rad/s
  follow the identified surge tau (1.5 s on the real firmware's motorboat, 1.1-2 s across its
  1.4-3 m/s steps): a reference no faster than the drive asks the feed-forward for nothing it
  cannot give, and an observer 4x slower than the drive's 1/tau does not fight the lag; the 10 s
  reference of identified_surge_heading left a 0 -> 2 m/s step 7 % short after 30 s.  Wave filter
  0.3 s: a calm-water planing hull, GPS velocity noise only.  Yaw and heading as
  identified_surge_heading (on the real motorboat: 30 deg step, 0 % overshoot, 0.2 deg steady).
surge: {law: dob, eta: 0.02, phi: 0.2, boundary: sat, observer_bandwidth_rad_s: 0.5, reference_time_constant_s: 2, measurement_filter_s: 0.3}
yaw_rate: {law: dob, eta: 1.0, phi: 0.5, boundary: sat, observer_bandwidth_rad_s: 0.3}
heading: {gain_per_s: 0.5, max_yaw_rate_deg_s: 20}
