name: mu_asv_ga2
profile: station-keeping
rate_hz: 50
source: >
  Seed 002's simple DPS with its GA2 gain set (Tables 5-6; the paper's GA2 favours heading).
  Runs on the identified first-order vehicle (mu_asv_identified).  Units as the paper's:
  distance in mm (E in mm/s), inputs as fractions of full PWM, heading in rad.
station:
  law: seed002
  seed002: {k1: 1.26e-3, alpha1_mm_s: 1.62e-5, s11_s: 4.25e-3, s12_s2: 5.98e-2, k2: 11.84, alpha2_rad_s: 3.14e-1, s21_per_s: 24.94}
safety: {on_cannot_hold: warn}   # the paper's law, for comparison: warned about, not stopped
