name: auv_surge_roll_robust
profile: surge-roll
rate_hz: 50
source: >
  The auv_2dof for a real link (the campaign's: 60 ms each way, plant mismatch mass +-20 %, drag
  +-30 %, fins +-15 %).  auv_surge_roll keeps seed 000's roll law for the paper's claim (0.45 %
  steady error with no delay); behind 120 ms of round trip it rolls through in 1 to 3 campaign cases
  of 30: rolling through, the hull is a pendulum that is inverted half of each revolution
  (sqrt(BG W / (I_x - K_pdot)) = 6.1 rad/s), and 0.14 s of delay is 0.85 rad of phase there.
  Roll rate on the dob law with a Smith predictor (prediction_s 0.14: 3 ticks each way and the
  tick of the command): the roll and its rate are integrated through the model over the inputs
  already sent, so the equivalent control meets the restoring moment where it will be; eta/phi
  = 25 /s, observer 4 rad/s.  Campaign roll cases (seed 1): 19 of 30 (no prediction: 3; without
  delay the same law: 29); the rest are fins 2-12 % weaker than the file, which roll 12-29 %
  fast (5 N m against BG W = 3.5 N m leaves little to brake with on the falling half).  Seed 000's
  own run (no delay) is not its job: 8 % steady error there.  Surge as auv_surge_roll.
surge: {law: dob, eta: 0.1, phi: 0.1, boundary: sat, observer_bandwidth_rad_s: 0.3, reference_time_constant_s: 2}
roll_rate: {law: dob, eta: 5.0, phi: 0.2, boundary: sat, observer_bandwidth_rad_s: 4.0, prediction_s: 0.14}
