name: auv_surge_roll_robust
profile: surge-roll
rate_hz: 50
source: >
  The auv_2dof for a real link (the campaign's: 60 ms each way, plant mismatch mass +-20 %, drag
  +-30 %, fins and propeller +-15 %).  auv_surge_roll keeps seed 000's roll law for the paper's
  claim (0.45 % steady error with no delay); behind 120 ms of round trip it rolls through in 1 to
  3 campaign cases of 30: rolling through, the hull is a pendulum that is inverted half of each
  revolution (sqrt(BG W / (I_x - K_pdot)) = 6.1 rad/s), and 0.12 s of delay is 0.74 rad of phase
  there.  Roll rate on the dob law with a Smith predictor, prediction_s 0.12: the measurement is
  3 ticks old and the command acts 3 ticks after it is sent, so the inputs of the last 6 ticks
  act between the two, and the one 6 ticks back is the one that moved the state the observer
  sees (0.14, a tick more, gives the observer an input a tick old: 0.15 cos(roll) rad/s^2 of
  false disturbance with a perfect model; campaign worst case 3.3 % against 0.7 %).  eta/phi =
  25 /s.  Observer 4 rad/s, observer_order 2: a fin weaker than the file leaves a disturbance
  -(1 - thrust) K / m44 that turns with sin(roll) once a revolution (6 rad/s^2 at 14 % weaker),
  which the first-order observer follows 1/(4 rad/s) late, and the Smith predictor carries it
  along the horizon at its estimated rate: weaker fins rolled up to 33 % fast (order 1 with
  everything else as here: 50 of 100 roll cases, worst 22 %).  The allocator models the fins'
  0.1 s lag and fin_response_time_s 0.02 leads them to answer in one tick (without the lead: 76
  of 100, the lag left inside a 25 /s loop).  Surge: eta 0.1 /s, phi 0.1 m/s (1 /s inside the
  layer), observer 0.3 rad/s (0.6 and 1 rad/s: the 5 Hz GPS speed noise moves the 3 s mean out
  of the 5 % band in 1-4 cases of 40), reference model 3 s (2 s: 11-18 % overshoot in 4 cases of
  100 in a following current or light drag, where the model's drag at the ground speed is up to
  10 N too high and the estimator's constant-velocity filter lags the accelerating hull by
  0.4 m/s; 3 s: worst overshoot 4.1 %, 4 s no better).  `sitl evaluate --campaign 200` (seed 1):
  speed 96 of 100 (was 92), roll 96 of 100 (was 53); 7 of the 8 that fail are plants whose
  propeller at full thrust cannot make 1.5 m/s over the ground against their current (1.26-1.42
  m/s at most), the 8th a speed case whose 3 s mean leaves the 5 % band at 40 s on GPS noise x1.75
  (as before).  Roll-rate error at worst 0.7 % (was 33 %), speed overshoot 4.1 % (was 12.8 %).
  Seed 0's 200: speed 96, roll 99, the 5 failures again out of thrust.  Seed 000's own run (no
  delay) is not its job.
surge: {law: dob, eta: 0.1, phi: 0.1, boundary: sat, observer_bandwidth_rad_s: 0.3, reference_time_constant_s: 3}
roll_rate: {law: dob, eta: 5.0, phi: 0.2, boundary: sat, observer_bandwidth_rad_s: 4.0, observer_order: 2,
            prediction_s: 0.12}
station: {fin_response_time_s: 0.02}
