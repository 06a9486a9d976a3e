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
  = 20 N against ~8 N of wind and wave drift at 10 m/s and Hs 0.3 m.
  Yaw, built for a lossy, slow link (tests: 20 % loss and 100 ms each way): held into the
  wind the hull is weathervane-unstable, so the rate loop needs authority (K = eta m33 = 31 N m)
  and a slope K/phi = 19 N m s/rad, but no more: the former 25 N m s/rad with an integral
  oscillated and lost the heading beyond 60 deg with 0.2 s of loop delay.  No integral (its lag
  was what destabilised) and an outer heading gain of 0.5/s; in the lockstep delay harness it
  holds 0.8 deg p95 with 100 ms each way and 40 % loss, 16 deg at 160 ms, fails at 200 ms.
surge: {eta: 0.4, phi: 0.2, integral_per_s: 0.3, reference_time_constant_s: 8, measurement_filter_s: 2}
yaw_rate: {eta: 4.0, phi: 1.6, boundary: sat, integral_per_s: 0.0}
heading: {gain_per_s: 0.5, max_yaw_rate_deg_s: 20}
station:
  along: {s11: 3.0, s12: 2.0, eta: 0.3, alpha: 0.3}
  lateral: {s11: 3.0, s12: 2.0, eta: 0.3, alpha: 0.3}
  actuator_time_constant_s: 2.0
  lateral_weight: 0.05
