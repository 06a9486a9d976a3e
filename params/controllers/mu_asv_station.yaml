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
  first-order wave motion.  Sliding surfaces S12 s^2 + S11 s + 1 = (2 s + 1)^2: critically
  damped at the 2 s the overdriven drive responds in; the former (2 s^2 + 3 s + 1) amplified
  the 0.3 m GPS noise through the estimator (p95 1.3-2.0 m on the heavy plant, now 0.6 m in
  the lockstep harness with the companion's estimator).  Switching gains exceed the
  expected disturbances: K = eta m11 = 20 N against ~8 N of wind and wave drift at 10 m/s
  and Hs 0.3 m.
  Yaw, built for a lossy, slow link (tests: 20 % loss and 100 ms each way): held into the
  wind the hull is weathervane-unstable, so the rate loop needs authority (K = eta m33 = 23 N m)
  and a slope K/phi = 14 N m s/rad, but no more: the former 25 N m s/rad with a rate integral
  oscillated and lost the heading beyond 60 deg with 0.2 s of loop delay.  No integral in the
  rate loop (even 0.1/s there loses 32 deg at 160 ms each way); the steady wind moment off the
  wind is taken by a slow integral in the heading loop instead (30 deg off the wind at 0.3 m/s:
  mean error 0-3 deg, none: 24 deg).  Lockstep delay harness, 20 % loss each way, p95 heading:
  0.5 deg without delay, 1.7 deg at 100 ms each way, 5 deg at 160 ms, 20 deg at 200 ms.
surge: {eta: 0.4, phi: 0.2, integral_per_s: 0.3, reference_time_constant_s: 8, measurement_filter_s: 2}
yaw_rate: {eta: 3.0, phi: 1.6, boundary: sat, integral_per_s: 0.0}
heading: {gain_per_s: 0.5, integral_per_s: 0.08, max_yaw_rate_deg_s: 20}
station:
  along: {s11: 4.0, s12: 4.0, eta: 0.3, alpha: 0.3}
  lateral: {s11: 4.0, s12: 4.0, eta: 0.3, alpha: 0.3}
  actuator_time_constant_s: 2.0
  lateral_weight: 0.05
