# Not a seed vehicle: an ordinary rudder + throttle boat wired as ArduPilot Rover's defaults
# (rudder on SERVO1, GroundSteering 26; throttle on SERVO3, Throttle 70), to stand for the real
# firmware's `--model motorboat` in tests without it.  A light, fast 2 m hull in calm water,
# sized so its speed-throttle points land on the real model's (../shared/ardupilot/README.md:
# ~1505 us 1 m/s, ~1520 us 2 m/s, ~1700 us 5.9 m/s; rudder answering in ~0.1 s).
name: motorboat
description: 2 m light motorboat, one throttle (SERVO3) and one rudder (SERVO1), as Rover's motorboat frame
frame: boat
dofs: [surge, sway, yaw]
hull:
  length_m: 2.0
  beam_m: 0.6
  draft_m: 0.1
  source: a 2 m RC-class planing hull (our assumption; the real SITL model gives no hull data)
rigid_body:
  mass_kg: 20.0
  yaw_inertia_kg_m2: 5.0
  source: 20 kg with battery and electronics (assumed); I_z = m (0.25 L)^2
added_mass:
  x_udot_kg: -2.0
  y_vdot_kg: -30.0
  n_rdot_kg_m2: -8.5
  source: REFERENCE.md section 5, small-craft rules X_udot = -0.1 m, Y_vdot = -1.5 m, N_rdot = -1.7 I_z
damping:
  source: >
    Surge purely quadratic so speed goes like sqrt(thrust), as the real model's points do:
    X_|u|u = -T(1700 us) / 5.9^2 = -50 / 34.8 = -1.436 (then 1520 us gives 1.87 m/s and
    1505 us 0.93 m/s).  Sway and yaw linear terms from 1 s time constants,
    Y_v = -(m - Y_vdot) / 1 s, N_r = -(I_z - N_rdot) / 1 s; quadratic yaw 10 N_r (REFERENCE.md).
  x_abs_u_u_kg_m: -1.436
  y_v_kg_s: -50.0
  n_r_kg_m2_s: -13.5
  n_abs_r_r_kg_m2: -135.0
windage:
  frontal_area_m2: 0.1
  lateral_area_m2: 0.3
  source: low deck and a small electronics box above water
wave_response:
  drift_coefficient: 0.2
  source: a small planing hull reflects little (as the otter)
battery:
  voltage_v: 14.8
  source: 4S battery pack; the linear thrust curve below is not voltage-scaled
actuators:
  - name: rudder
    kind: rudder
    x_m: -0.95
    area_m2: 0.01
    lift_slope_per_rad: 2.5
    drag_coefficient_per_rad2: 1.0
    max_angle_deg: 35.0
    max_rate_deg_s: 350.0
    servo_function: 26
    servo_channel: 1
    source: >
      a 10 x 10 cm spade rudder at the transom; 350 deg/s so full over takes 0.1 s (the real
      model's rudder answers in ~0.1 s); lift slope 2.5 /rad as the touristant's
  - name: throttle
    kind: thruster
    curve: linear
    max_forward_n: 100.0
    max_reverse_n: 50.0
    deadband_us: 0.0
    lag_s: 0.1
    x_m: -0.9
    servo_function: 70
    servo_channel: 3
    source: >
      brushless outboard, 100 N (10 kgf) bollard at 1900 us, linear with no dead band (the real
      model answers from 1505 us); half astern; 0.1 s motor lag
