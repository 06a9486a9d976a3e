name: ardusub_vectored_surge_roll
profile: surge-roll
rate_hz: 50
source: >
  Seed 000's surge and roll-rate SMC (auv_surge_roll's eta and phi) with the disturbance-observer
  law (law: dob): the vehicle file's model (auv_2dof, seed 000's AUV) is evaluated on the
  reference, never on the measurement.  For ArduSub's Vectored frame, driven through its forward
  and roll pilot axes: that frame is not seed 000's AUV, and auv_surge_roll's seed law feeds the
  measured roll rate back through the AUV's damping and restoring model, which ran away on the
  real firmware (10 deg/s asked, 34 deg/s mean and 79 deg/s peaks, still rolling at 38 deg/s after
  the set-point went back to 0).  With dob (real ArduSub SITL, vectored, 5x, default_surge-roll):
  surge 0.50 m/s held, 0.493 during the roll; roll rate 10.5 deg/s mean over the second half of
  the 10 deg/s step, peaks 28 / -19 deg/s through inverted (the frame's restoring moment, unknown
  to the model); 0.0 deg/s once stopped.  The roll observer's 3 rad/s (1 rad/s: 8.9 deg/s mean,
  47 deg/s peaks) takes the restoring moment the model gets wrong within a third of a second;
  surge 0.5 rad/s.
surge: {law: dob, eta: 0.3, phi: 0.1, boundary: sat, observer_bandwidth_rad_s: 0.5}
roll_rate: {law: dob, eta: 2.0, phi: 0.1, boundary: sat, observer_bandwidth_rad_s: 3.0}
