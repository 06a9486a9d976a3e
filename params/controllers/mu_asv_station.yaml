name: mu_asv_station
profile: station-keeping
rate_hz: 50
source: >
  Dynamic positioning of the mu_asv: seed 002's distance SMC with integral servo along and
  across the hull, heading by a yaw-rate SMC on the bow thruster under a heading loop.
  The bow thruster yaws the hull as much as it pushes it sideways, so sway gets a low
  allocation weight: hold station with the bow into the weather.  The slow main drive
  (13.6 s) is overdriven to respond in ~2 s, serves surge only, and surge set-points pass
  a reference model matched to it; speed is low-passed (2 s) so the loop does not fight
  first-order wave motion.  Switching gains exceed the expected disturbances: K = eta m11
  = 20 N against ~8 N of wind and wave drift at 10 m/s and Hs 0.3 m; yaw K = 15 N m.
surge: {eta: 0.4, phi: 0.2, integral_per_s: 0.3, reference_time_constant_s: 8, measurement_filter_s: 2}
yaw_rate: {eta: 2.0, phi: 0.6, boundary: sat, integral_per_s: 1.0}
heading: {gain_per_s: 1.0, max_yaw_rate_deg_s: 20}
station:
  along: {s11: 3.0, s12: 2.0, eta: 0.3, alpha: 0.3}
  lateral: {s11: 3.0, s12: 2.0, eta: 0.3, alpha: 0.3}
  actuator_time_constant_s: 2.0
  lateral_weight: 0.05
