name: otter_surge_heading
profile: surge-heading
rate_hz: 50
source: >
  The otter (2 m catamaran, two fixed propellers, skid steering) with disturbance-observer SMC
  (law: dob, companion/control/disturbance.py).  Its propellers answer in 0.1 s, so the loops
  may be fast; what bounds them is the GPS speed noise and the waves.  Surge: eta/phi = 1 /s,
  observer 0.2 rad/s (at 0.5 the estimator's lag, taken for a disturbance, rang: 13-20 % overshoot in
  calm water, now 2-3 %), a 3 s reference model (2 x 48 N give 3 m/s: a 1 m/s step needs no
  saturation), no wave filter (it doubled the overshoot in following seas).  Yaw (differential thrust, m33 = 54 kg m^2): eta/phi = 2 /s,
  observer 1 rad/s; heading loop 0.8 /s, at most 30 deg/s.  The linear thrust curve's 20 us dead
  band is jumped for any command over 1 % of full thrust (thruster_dead_zone).
surge: {law: dob, eta: 0.3, phi: 0.6, observer_bandwidth_rad_s: 0.2, reference_time_constant_s: 3}
yaw_rate: {law: dob, eta: 1.0, phi: 0.5, boundary: sat, observer_bandwidth_rad_s: 1.0}
heading: {gain_per_s: 0.8, max_yaw_rate_deg_s: 30}
station:
  actuator_time_constant_s: 0.5
  thruster_dead_zone: 0.01
