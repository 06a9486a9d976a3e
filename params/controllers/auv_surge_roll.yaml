name: auv_surge_roll
profile: surge-roll
rate_hz: 50
source: >
  Seed 000: surge SMC eq. (14) and roll SMC eq. (26) with K = |(m - X_udot) eta| and
  K = |(I_x - K_pdot) eta|, sat(S/phi); a small integral inside the boundary layer removes
  the steady error the propeller's dead band and model error leave.  Rolling through at a
  constant rate, the restoring moment -BG W sin(phi) turns once a revolution (36 s at 10 deg/s)
  and the propeller's torque is not in the model: a thin boundary layer (0.1 rad/s) and a
  stronger integral (2/s) keep the roll-rate error under 0.5 % (`sitl evaluate`; with 0.2 and
  0.5/s it was 5.5 %).
surge: {law: seed, eta: 0.3, phi: 0.1, boundary: sat, integral_per_s: 0.3}
roll_rate: {law: seed, eta: 2.0, phi: 0.1, boundary: sat, integral_per_s: 2.0}
