name: identified_surge_roll
profile: surge-roll
rate_hz: 50
source: >
  Surge and roll-rate SMC on seed 002's first-order models (rate_dot = (E g - rate) / tau) for a
  sub identified by `companion init` + `steptest` + `identify` (ArduSub's Vectored frame through
  its forward and roll pilot axes, in MANUAL: the roll input is a roll moment), with the
  disturbance-observer law (law: dob) on both loops: the model is evaluated on the set-point, never
  on the measurement, so a wrong E scales the feed-forward but never feeds the measured rate back
  through 1/E (the seed law does, and on the same first-order plant in tests/companion/
  test_sub_roll.py it rolls on at ~96 deg/s through the stop with E halved).  Surge: the real
  ArduSub SITL's identified drive answers in tau 0.37-0.73 s (gains 0.05-0.30) on a 5 Hz GPS
  speed; eta 0.1 /s and phi 0.3 m/s as ardusub_vectored_surge_roll (tighter limit-cycled there on
  that speed), a 2 s reference model (a few drive taus: the step does not ask the feed-forward for
  a jump the 5 Hz speed cannot confirm), a 0.5 rad/s observer and a 0.3 s filter on the GPS speed's
  noise.  Roll: the identified rate lag is fast (tau 0.03-0.06 s) but the frame's righting moment,
  which the first-order model does not have, takes up to ~0.5 of input at 60-90 deg of roll and
  comes and goes once a revolution: ardusub_vectored_surge_roll's roll loop (eta 2 /s, phi 0.1
  rad/s, observer 3 rad/s: it takes that moment within a third of a second) on the identified
  model.  k_min 0.04: eta tau / E, the switching gain from eta, is 2 x 0.05 / 1.94 = 0.05 of input
  for the identified sub and halves when E is overestimated two-fold; the floor keeps it near the
  identified value.  Measured on the real ArduSub SITL (vectored, 5x, tests/companion/runtime/
  test_real_firmware_sub_identified.py: init -> steptest -> identify -> run, default_surge-roll,
  second-half means; four runs, two of them with an earlier free eq. (7) fit that put roll E at
  1.86 rad/s per gain, two with the mean-rate fit identify now makes, 1.94): surge 0.5001-0.5002
  m/s; roll 9.89-9.95 deg/s, within 0.2 deg/s after the stop; with the file's roll E x0.5:
  9.98-10.16 deg/s, x2: 9.81-9.85 deg/s, surge and the stop the same.  The bundled stand-in plant (test_sub_roll.py) with E x0.5 / x2 and tau x0.5 / x1.5:
  10.00-10.17 deg/s.  While rolling, the companion's surge (GPS velocity on the heading) reads
  0.54-0.56 m/s: the rolled frame yaws and pitches as it turns (MANUAL holds neither), so heading
  and body axes part; the issue judges surge on the surge step.
surge: {law: dob, eta: 0.1, phi: 0.3, boundary: sat, observer_bandwidth_rad_s: 0.5, reference_time_constant_s: 2, measurement_filter_s: 0.3}
roll_rate: {law: dob, eta: 2.0, phi: 0.1, boundary: sat, observer_bandwidth_rad_s: 3.0, k_min: 0.04}
