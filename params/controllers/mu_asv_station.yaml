name: mu_asv_station
profile: station-keeping
rate_hz: 50
surge_measurement: gps_fix
source: >
  Dynamic positioning of the mu_asv with disturbance-observer SMC (law: dob, see
  companion/control/disturbance.py): each loop cancels an on-line estimate of the lumped
  disturbance (wind, wave drift, current, model error), so the switching gains only cover the
  observer's error and every loop is sized from the actuator it drives, not from the sea.
  Main drive: lag 13.6 s, overdriven by the allocator to respond in 2 s (actuator_time_constant_s).
  A loop much faster than that is a relay: the former surge loop (eta/phi = 2 /s with a 2 s
  filter) swung the mains end to end in a ~10 s limit cycle.  Surge: eta/phi = 0.25 /s, one
  eighth of the drive's bandwidth, observer 0.3 rad/s, a 5 s reference model, 1 s wave filter.
  Surge measurement (surge_measurement gps_fix): each GPS fix's own velocity along the heading
  at that fix, held between fixes, not the position filter's velocity rotated by the heading of
  the moment: in beam seas the hull yaws +-15-20 deg at the wave period and the filter's
  velocity, lagging the turning, read the mean surge 2 % high (campaign case 139: 0.996 against
  0.975 m/s), so the boat ran slow and left the 5 % band on wave groups.  Campaign speed steps
  43 -> 52 of 66 (seed 2: 41 -> 44); the 1 s filter above averages the 5 Hz fixes' noise.
  coupling_filter_s 2.0 (the drive's response): the loop's feed-forward of the Coriolis force
  (m + X_vr) v r and X_rr r^2, low-passed before it is cancelled.  In quartering seas the hull
  yaws +-20 deg at the encounter period with +-0.4 m/s of sway; that force (tens of N at twice
  the wave frequency), overdriven x6.8 towards the 2 s drive, swung the mains end to end under
  way (case 143: std 232 us, case 46: 114 us).  Campaign steps (seed 1), mains std at steady
  state: median 49 -> 24 us (heading), 56 -> 28 us (speed), p90 154 -> 58 / 167 -> 65 us, cases
  over 60 us 28 -> 7 / 33 -> 8; speed steps passed 53 -> 56 of 67, heading 53 of 66 as before.
  A steady turn's force still reaches the drive (after 2 s).  The surge observer takes the
  thrust through the same 1 s filter as the speed it compares it with (a change of thrust read
  as a disturbance for the filter's time before: 3.2 N on a 0.3 -> 1 m/s step on a hull that is
  its model, now 0.23 N): speed steps 56 -> 58 of 67.  The same on the position loops' observers
  cost the lossy link's heading (seed 3: 2.35 -> 2.41 deg) for no position gained: not used.
  Position (along and across the hull): the loop s^2 (2 s + 1)(1 s + 1) + k_v s + k_p with the
  2 s drive and a 1 s velocity (wave) filter, k_v = S11/S12 = 0.17 /s and k_p = 1/S12 = 0.012 /s^2
  (S12 = 83, S11 = 14): roots zeta >= 0.61, slowest 0.12 /s; of the sets near the best-damped
  ones it keeps the most margin on the lossy link (p95 2.1-4.1 deg there; S12 = 100, S11 = 15:
  7-10 deg).  The former (2 s + 1)^2 surfaces gave k_v = 1 /s, which is unstable behind the
  drive: in calm water the mains swung +-250 us in a 15 s limit cycle (p95 1.1 m).  Demo sea,
  three seeds: p95 0.20-0.46 m, mains std 48-52 us.
  Yaw (bow thruster, 0.3 s lag, led by the allocator to respond in 0.15 s: fast_response_time_s):
  held into the wind the hull is weathervane-unstable and the waves yaw it hard, so the rate loop
  keeps its authority (K = eta m33 = 22 N m, slope K/phi = 22 N m s/rad), a 1.6 rad/s observer
  takes the wind and wave moment and the heading loop is proportional (0.8 /s): the observer gives
  the integral action.  A turn in strong wind changes the wind's moment as it goes, so the observer
  and the slope must follow it: the set before the former (eta 2, 0.5 rad/s, 0.5 /s) overshot
  10-35 % in 8-12 m/s wind; in the campaign's +30 deg steps (`sitl evaluate --campaign 200
  --vehicles mu_asv`) it passed 32 of 66, the former (0.8 rad/s) 48 of 66 (46 on seed 2) and
  this one 52 of 66 on seeds 1 and 2 (overshoot failures 12 -> 5-6; case 164, 9.9 m/s from
  47 deg: 18 -> 11 %).  The observer differences the measured yaw rate, so at 1.6 rad/s its
  estimate carried the yaw-rate noise into the command: the bow's PWM changed 18.6 us a tick in
  the demo's sea (12.8 at 0.8 rad/s) and sat at neutral 68 % of the time; observer_filter_s 0.05
  (a first-order filter of 2.5 ticks on the estimate only) brings that to 11.7 us and 74 %.
  Faster still is not safer: 2.0-2.5 rad/s passed 53 of 66 but lost the heading with 160 ms each
  way and 20 % loss (p95 4-15 deg), and so did a lead to 0.07-0.1 s with a yaw-rate filter (a
  lead alone to 0.1 s passed 54-55 of 66 with the bow changing 22-33 us a tick).  A faster loop behind the
  link's delay needs its Smith predictor (prediction_s 0.16 s): without it the 20 % loss and 160 ms
  each way test lost the heading (p95 39 deg); with it p95 0.43 / 0.35 / 0.42 m, 1.14 / 1.73 /
  0.74 deg there (seeds 1-3; 0.8 rad/s: 0.88-1.46 deg; the set before, no predictor: 0.58-0.75 m,
  1.7-2.2 deg).  A prediction of the whole round trip (0.24-0.3 s) costs the campaign's steps 4
  passes of 24 (the plant differs from the model it predicts with).  A yaw-rate low-pass (even
  0.04 s) costs the unstable yaw loop its phase behind that delay (p95 2.3 deg on seed 3).
  Weathervaning, the heading as the lateral actuator (weathervane_law position, see
  profiles._weathervane_on_position): the bow thruster cannot hold the hull across a current (0.4
  m/s on the beam: p95 55 m on a fixed heading) and the mains serve surge alone, so sideways the
  hull moves only by turning its along force.  The held heading turns at
  atan2(8 Y_pos, |X| + 5 N) / 20 s, Y_pos the lateral loop's correction, until that loop asks for
  nothing: on the point, the bow where the weather needs no force across it; scaled by
  (weather force / 5 N)^2 below 5 N (weathervane_min_force_n), so that in calm water GPS noise
  does not walk the heading (at full rate it went 50-180 deg round in 150 s; now 0.4-1.8 deg).
  The former law turned towards the weather's force once more than 5 N of it was across the bow:
  it rested wherever that force was balanced, however far the boat had drifted, and under 5 N
  not at all (across a 0.1 m/s current p95 4.4 m, now 0.34 m; beam-on to 10 m/s wind 2.2-2.5 m,
  now 0.33-1.1 m over seeds 1-3).  Of the gains, 8 / 5 N / 20 s passed the most of the campaign's
  first 30 station cases on seeds 1 and 2 (G 4 or 12-16, F_ref 2.5-3 or 10, T 15 or 30: fewer; a
  faster turn costs the heading, a slower one the position).
  weathervane_error_dead_band_m 0.4: under 5 N of weather the turn had almost no authority, so a
  weak current drifted the boat metres (campaign case 168, 0.03 m/s across the bow in 0.8 m/s
  wind: p95 3.4 m; case 186, dead calm but 0.03 m/s: 2.2 m); a lateral error beyond 0.4 m (what
  GPS noise leaves in calm water: p95 0.27-0.37 m) now gives it authority, fully at 0.8 m.  Calm
  water unchanged (heading within 2.2 deg); the campaign's 67 station cases (seed 1): cases over
  1.5 m 12 -> 5, median p95 0.92 -> 0.76 m, p90 2.3 -> 1.4 m.  With authority from the error alone
  (|e| / 0.3 m, no dead band) the heading walked round in calm water (seed 2: 360 deg in 150 s).  The held heading's
  rate is fed forward to the heading loop (a proportional loop lags a turning set-point by rate /
  gain): the campaign's station heading failures 8 -> 0.  A proportional part of the turn
  (the bow pointed further at once) passed 13-22 of 67 but lost the heading over the lossy link
  (p95 6-8 deg against 2): not used.
  weathervane_fast_angle_deg 60 and navigation accel_std_m_s2 0.2: of the 67 station cases
  left failing, most were the first minute's drift not yet made good: started bow into the wind
  with a current across it, the bow turned at 1 / 20 s (90 deg in most of a minute) while the
  current swept the boat 4-7 m off (case 105, 0.5 m/s: 7.4 m, p95 2.2 m).  Far off its rest the
  turn now runs (1 + angle / 60 deg) times faster (case 105: 4.5 m, p95 0.87 m); near its rest
  it keeps the slow pace (with 0.15 below, seed 1: 20 deg turned too readily, 15 of 67 over
  1.5 m; 30 / 45 / 60 deg passed 14 / 17 / 16; 45 cost the lossy link's heading, p95 2.04 deg
  against the test's 2, 60 leaves 1.81).  The position
  filter's process noise 0.2 instead of 0.3 keeps a fifth of the GPS velocity noise (x1-2 in
  the campaign) out of the position loops; 0.15 helped the campaign as much but cost calm water
  (p95 0.42 m, mains std 45-50 us), 0.1 and below lag (0.04: median 1.37 m).  Campaign station
  cases, seed 1 / seed 2: passes 8 -> 14 / 18 -> 22, over 1.5 m 5 -> 1 / 7 -> 4, median p95
  0.76 -> 0.72 / 0.70 -> 0.58 m, p90 1.38 -> 1.10 / 1.53 -> 1.07 m; the speed and heading tasks
  unchanged (53 and 53 of 67 and 66); calm water p95 0.29 / 0.36 / 0.29 m (seeds 1-3, before
  0.33 / 0.37 / 0.27), mains std 32-43 us; 160 ms each way and 20 % loss: heading p95 0.66 /
  1.81 / 0.96 deg.  Adding the weather's own force across the hull to the turn (the bow also
  pointed into the weather before the boat drifts) was worse: median 0.76 -> 0.93 m.
  guidance stopping_decel_m_s2 0.2: a hold entered under way (the demo: at 1 m/s) holds where
  the boat stops braking at 0.2 m/s^2, 2.5 m ahead, as ArduPilot's Loiter holds its stopping
  point; held where the step began, the boat ran 5.2 m past it with the mains full astern and
  was back within 0.5 m after ~50 s; then 2.5 m past, ~25 s (0.1: 5 m ahead, it stopped short and
  backed 2.7 m off).  guidance brake_decel_m_s2 0.2: such a hold now first brakes on the speed loop
  (its set-point falling at 0.2 m/s^2, then 0 until the boat is under 0.1 m/s) and is taken where
  the boat came to rest, 8.2-8.5 m on, the along loop's observer starting from the surge loop's
  estimate: the position loop at 1 m/s had run the mains full astern 7.4 s (the x6.8 overdrive of
  the 2 s drive turns a modest braking force into the end stop) and the boat 2.6-2.8 m past the
  point; now 0-0.5 s astern, 0.24-0.33 m past, within 0.5 m from 12 s on, p95 after 60 s 0.23-0.30
  m (seeds 1-3; 0.28 / 0.24 m before on seeds 1-2).  0.1 and 0.05 stop 10.6 / 15.5 m on, no better;
  the observer from 0, the wind set the boat back 0.35 m/s after the hold began (within 0.5 m only
  from 32 s).
  thruster_dead_zone 0.02: commands under 2 % of a T200's thrust stay neutral instead of jumping
  its +-36 us dead band on every sign change of the sensor noise (the bow led to 0.15 s dithered
  at 10 us/tick with 1 %; 2.7 with 2 %, heading p95 0.5 deg).
  thruster_dead_zone_demand_s 0.3: but a steady need under the zone was dropped too.  Under way
  in calm water on the real firmware (an attitude without noise) the heading rested up to the
  zone's width off, 2.2 deg (README's comparison table: "heading 0, 2.21 deg / never"), and a
  light wind's moment (2 m/s on the beam) pulsed the bow across the zone's edge 13 times a
  second.  A command under the zone is now given when its 0.3 s low-pass is past half the zone
  with its sign (the noise averages out of it): 1.8 starts a second, heading p95 0.68 -> 0.22
  deg there; calm water without noise, the demo's steps' steady error 0.43-0.60 -> 0.29-0.37
  deg.  The demo's sea as before (hold p95 0.33 / 0.15 m, seeds 1 / 2), campaign heading steps
  53 of 66 as before.  Deciding on the low-pass for every command (not only those under the
  zone) cut the bow's starts in waves 6.8 -> 2.5 a second but lost the campaign 8 heading steps:
  the low-pass lags the wave-frequency yaw the bow answers.  Its cost: over 160 ms each way with
  20 % loss the small commands it gives are noisy, heading p95 0.66 / 1.81 / 0.96 -> 1.94 / 1.67 /
  2.35 deg (seeds 1-3; 1.0 s: 1.28 / 1.63 / 2.16; 2.0 s: 0.81 / 2.07 / 1.22; three quarters of
  the zone instead of half: 1.17 / 1.78 / 2.13, but the light wind's p95 0.43 deg).
  thruster_dead_zone_start_s 0.06: the sensors' noise, led x2 to the bow, still lifted its command
  past the zone for a tick or two at a time, each a start that gave no thrust (the 0.3 s T200
  barely turns in 20 ms): holding in the demo test's sea the bow was neutral 87-90 % of the time
  and started 4.0-4.4 times a second, pulses of 1.5 ticks.  A neutral bow now starts on a command
  under 1.5 zones only once it has lasted 0.06 s (three ticks); a larger one starts it at once.
  The demo test's mission (seeds 1 / 2): bow starts holding 4.4 / 4.0 -> 1.7 / 1.3 a second, its
  mean |PWM change| 9.1 / 8.3 -> 3.8 / 2.9 us a tick, at 1 m/s 3.2 / 3.4 -> 0.9 / 0.7 starts; hold
  p95 0.35 / 0.16 m as before, heading p95 0.82 / 0.68 -> 0.88 / 0.80 deg.  Campaign (seed 1):
  heading 53 of 66, station 12 of 67, as before.  160 ms each way and 20 % loss, seeds 1-8:
  heading p95 median 2.10 -> 1.98 deg.  Starting at once from 2 zones instead of 1.5 cut the starts
  further (1.1 / 0.8) but lost that link's heading (median 2.55 deg); 0.04 s was no better there.
surge: {law: dob, eta: 0.05, phi: 0.2, observer_bandwidth_rad_s: 0.3, reference_time_constant_s: 5, measurement_filter_s: 1.0, coupling_filter_s: 2.0}
yaw_rate: {law: dob, eta: 3.0, phi: 1.0, boundary: sat, observer_bandwidth_rad_s: 1.6, observer_filter_s: 0.05, prediction_s: 0.16}
heading: {gain_per_s: 0.8, max_yaw_rate_deg_s: 20}
station:
  along: {law: dob, s11: 14.0, s12: 83.0, eta: 0.05, alpha: 4.0, observer_bandwidth_rad_s: 0.3, measurement_filter_s: 1.0}
  lateral: {law: dob, s11: 14.0, s12: 83.0, eta: 0.05, alpha: 4.0, observer_bandwidth_rad_s: 0.3, measurement_filter_s: 1.0}
  actuator_time_constant_s: 2.0
  fast_response_time_s: 0.15
  weathervane_time_constant_s: 20.0
  weathervane_law: position
  weathervane_position_gain: 8.0
  weathervane_error_dead_band_m: 0.4
  weathervane_fast_angle_deg: 60.0
  weathervane_reference_force_n: 5.0
  thruster_dead_zone: 0.02
  thruster_dead_zone_demand_s: 0.3
  thruster_dead_zone_start_s: 0.06
  lateral_weight: 0.05
navigation: {accel_std_m_s2: 0.2}
guidance: {stopping_decel_m_s2: 0.2, brake_decel_m_s2: 0.2}
safety: {on_cannot_hold: into_wind}
