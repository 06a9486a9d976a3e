name: mu_asv_tuned
profile: station-keeping
rate_hz: 50
source: >
  Written by sitl tune (NSGA-II, population 200, 20 generations, seed 1)
  on: hold (0, 0) heading 0 deg for 60 s from (-3, 0) m, 15 deg; wind 10 m/s from 0 deg (gusts 1 m/s), Hs 0.3 m, seed 1; control 50 Hz.
  Objectives: rms distance 1.387 m, rms heading 3.45 deg, chatter 2.10 us/tick; dominates GA1 (rms_distance_m +72 %, rms_heading_deg +93 %, chatter_us +76 % better), on 4 of 4 seas; dominates GA2 (rms_distance_m +70 %, rms_heading_deg +93 %, chatter_us +76 % better), on 4 of 4 seas.
  Runs on the identified first-order vehicle (mu_asv_identified).
station:
  law: seed002
  seed002: {k1: 0.000334521, alpha1_mm_s: 0.0007647, s11_s: 1.45756, s12_s2: 0.00216698, k2: 1.02814, alpha2_rad_s: 0.781803, s21_per_s: 1.76804}
safety: {on_cannot_hold: warn}   # the paper's law, for comparison: warned about, not stopped
