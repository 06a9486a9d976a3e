name: identified_surge_roll
profile: surge-roll
rate_hz: 50
source: >
  DRAFT
surge: {law: dob, eta: 0.1, phi: 0.3, boundary: sat, observer_bandwidth_rad_s: 0.5, reference_time_constant_s: 2, measurement_filter_s: 0.3}
roll_rate: {law: dob, eta: 2.0, phi: 0.1, boundary: sat, observer_bandwidth_rad_s: 3.0, k_min: 0.04}
