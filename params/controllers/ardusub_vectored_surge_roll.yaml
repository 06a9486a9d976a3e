name: ardusub_vectored_surge_roll
profile: surge-roll
rate_hz: 50
source: >
  Seed 000's surge and roll-rate SMC with the disturbance-observer law (law: dob): the vehicle
  file's model (auv_2dof, seed 000's AUV) is evaluated on the reference, never on the
  measurement.  For ArduSub's Vectored frame, driven through its forward and roll pilot axes:
  that frame is not seed 000's AUV, and auv_surge_roll's seed law feeds the measured roll rate
  back through the AUV's damping and restoring model, which ran away on the real firmware
  (10 deg/s asked, 34 deg/s mean and 79 deg/s peaks, still rolling at 38 deg/s after the
  set-point went back to 0).  Roll: auv_surge_roll's eta 2 /s and phi 0.1 rad/s, observer
  3 rad/s (1 rad/s: 8.9 deg/s mean, 47 deg/s peaks): it takes the frame's restoring moment, which
  the model gets wrong, within a third of a second.  Surge: the AUV's mass is not this frame's,
  and auv_surge_roll's eta 0.3 / phi 0.1 with a 0.5 rad/s observer limit-cycled on the 5 Hz GPS
  speed (0.39-0.51 m/s, +-30 us, in two runs of four); eta 0.1 /s, phi 0.3 m/s, observer
  0.3 rad/s and auv_surge_roll's 0.3 /s integral: 0.512-0.513 m/s in four runs of four.
  Measured (real ArduSub SITL, vectored, 5x, default_surge-roll, second-half means): surge
  0.512 m/s; roll 10.2-10.5 deg/s, peaks 28 / -19 deg/s through inverted; 0.0 deg/s after the stop.
surge: {law: dob, eta: 0.1, phi: 0.3, boundary: sat, observer_bandwidth_rad_s: 0.3, integral_per_s: 0.3}
roll_rate: {law: dob, eta: 2.0, phi: 0.1, boundary: sat, observer_bandwidth_rad_s: 3.0}
