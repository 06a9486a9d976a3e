name: identified_surge_heading
profile: surge-heading
rate_hz: 50
source: >
  Surge and yaw-rate SMC on seed 002's first-order models (rate_dot = (E g - rate) / tau):
  u_eq = (rate + tau rate_d_dot) / E, K from eta; the integral inside the boundary layer
  absorbs what the linear model misses of the real (quadratic-drag) hull.
surge: {eta: 0.05, phi: 0.05, boundary: sat, integral_per_s: 0.3, reference_time_constant_s: 5}
yaw_rate: {eta: 0.5, phi: 0.3, boundary: sat, integral_per_s: 0.5}
heading: {gain_per_s: 0.8, max_yaw_rate_deg_s: 20}
