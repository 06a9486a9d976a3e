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
  0.5/s it was 5.5 %).  Surge now on the dob law (companion/control/disturbance.py): eta/phi = 1 /s,
  observer 0.3 rad/s, a 2 s reference model; in the campaign (current to 0.5 m/s, mass +-20 %,
  thrust +-15 %, 120 ms delay) 17 of 20 speed cases passed (the seed law: 11).  Roll rate stays
  on the seed law with its integral: on dob (eta/phi = 5 /s, observer 2 rad/s) the campaign's roll
  cases passed 10 of 20 (seed: 1 of 20) but seed 000's own run lost its claim (steady error 7.1 %
  against 0.45 %).  The fins' 5 N m are barely more than BG W = 3.5 N m: a weaker plant cannot
  roll through at all.
surge: {law: dob, eta: 0.1, phi: 0.1, boundary: sat, observer_bandwidth_rad_s: 0.3, reference_time_constant_s: 2}
roll_rate: {law: seed, eta: 2.0, phi: 0.1, boundary: sat, integral_per_s: 2.0}
