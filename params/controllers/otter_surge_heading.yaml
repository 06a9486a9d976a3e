name: otter_surge_heading
profile: surge-heading
rate_hz: 50
source: >
  The otter (2 m catamaran, two fixed propellers, skid steering) with disturbance-observer SMC
  (law: dob, companion/control/disturbance.py).  Its propellers answer in 0.1 s, so the loops
  may be fast; what bounds them is the GPS speed noise and the waves.  Surge: eta 0.15, phi 0.6
  (eta/phi = 0.25 /s; at 0.5 /s the loop, on a GPS speed that lags the hull by about 1 s, pushed
  with the first-order wave surge instead of against it and raised it (three following-sea
  cases, surge std after 30 s: 0.33-0.45 m/s at 0.5 /s, 0.30-0.42 now, 0.22-0.40 with no
  feedback): `sitl evaluate --campaign 200` speed 43 -> 52 of 100 cases, seed 1 (means over 1.5
  encounter periods; over two, as the judge now takes them: 66 of 100, the first 40 cases 26 -> 29);
  31 -> 41 of the first 100 of seed 0; 0.17 and 0.1 /s no better, 40 and 38), observer 0.2 rad/s
  (at 0.5 the estimator's lag, taken for a disturbance, rang: 13-20 % overshoot in calm water, now
  2-3 %), a 3 s reference model (2 x 48 N give 3 m/s: a 1 m/s step needs no saturation), no wave
  filter (it doubled the overshoot in following seas; a 0.3 s low-pass on this loop cost 3 of 40).
  What fails still is the waves' own surge: at Hs 0.3-0.5 m the hull's surge has a std of 0.2-0.45
  m/s at the encounter period, and a mean over 1.5 periods keeps a fifth of that (the boxcar's first
  side lobe); with the true speed fed back and no delay the file passes 23 of the first 40 speed
  cases of seed 0 (17 as it runs).  Yaw (differential thrust, m33 = 54 kg m^2): eta/phi = 2 /s,
  observer 1 rad/s; heading loop 0.8 /s, at most 30 deg/s.  The linear thrust curve's 20 us dead
  band is jumped for any command over 1 % of full thrust (thruster_dead_zone).
surge: {law: dob, eta: 0.15, phi: 0.6, observer_bandwidth_rad_s: 0.2, reference_time_constant_s: 3}
yaw_rate: {law: dob, eta: 1.0, phi: 0.5, boundary: sat, observer_bandwidth_rad_s: 1.0}
heading: {gain_per_s: 0.8, max_yaw_rate_deg_s: 30}
station:
  actuator_time_constant_s: 0.5
  thruster_dead_zone: 0.01
