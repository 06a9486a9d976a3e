name: mu_asv_ga1
profile: station-keeping
rate_hz: 50
source: >
  Seed 002's simple DPS with its GA1 gain set (Tables 5-6; the paper's GA1 favours position).
  Runs on the identified first-order vehicle (mu_asv_identified).  Units as the paper's:
  distance in mm (E in mm/s), inputs as fractions of full PWM, heading in rad.
station:
  law: seed002
  seed002: {k1: 1.13e-3, alpha1_mm_s: 5.49e-1, s11_s: 6.81e-2, s12_s2: 5.74e-4, k2: 20.59, alpha2_rad_s: 2.15e-2, s21_per_s: 26.24}
safety: {on_cannot_hold: warn}   # the paper's law, for comparison: warned about, not stopped
