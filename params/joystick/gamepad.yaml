name: gamepad
source: linux
device: /dev/input/js0
timeout_s: 0.5
source_note: >
  A USB gamepad on the onboard computer (Xbox-style layout under the Linux joystick driver):
  left stick up/down = surge (axis 1, up is negative, so inverted), right stick left/right =
  yaw (axis 3), left stick left/right = lateral / bow thruster (axis 0).  A toggles
  AUTO/MANUAL, LB is the dead-man, START arms, BACK disarms.
axes:
  surge: {axis: 1, invert: true, deadzone: 0.08, expo: 0.3}
  yaw: {axis: 3, deadzone: 0.08, expo: 0.3}
  lateral: {axis: 0, deadzone: 0.08}
buttons: {toggle_mode: 0, deadman: 4, arm: 7, disarm: 6}
