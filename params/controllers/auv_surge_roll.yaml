name: auv_surge_roll
profile: surge-roll
rate_hz: 50
source: >
  Seed 000: surge SMC eq. (14) and roll SMC eq. (26) with K = |(m - X_udot) eta| and
  K = |(I_x - K_pdot) eta|, sat(S/phi); a small integral inside the boundary layer removes
  the steady error the propeller's dead band and model error leave.
surge: {eta: 0.3, phi: 0.1, boundary: sat, integral_per_s: 0.3}
roll_rate: {eta: 2.0, phi: 0.2, boundary: sat, integral_per_s: 0.5}
