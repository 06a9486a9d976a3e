name: touristant_surge_heading
profile: surge-heading
rate_hz: 50
source: >
  Tuned in the lockstep closed loop (sitl/closed_loop.py) for a 0 -> 2 m/s surge step and
  90 degree heading steps with the propeller + rudder: overshoot ~1 %, settling < 10 s.
surge: {eta: 0.2, phi: 0.3, boundary: sat, integral_per_s: 0.1, reference_time_constant_s: 6}
yaw_rate: {eta: 0.2, phi: 0.05, boundary: sat, integral_per_s: 0.5}
heading: {gain_per_s: 0.4, max_yaw_rate_deg_s: 10}
