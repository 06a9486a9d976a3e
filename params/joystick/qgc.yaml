name: qgc
source: mavlink
trusted_sysids: [255]
timeout_s: 0.5
source_note: >
  QGroundControl's joystick on the land station, arriving as MANUAL_CONTROL through the
  companion's ground-station endpoint: x forward, y right, r yaw (all -1000..1000).
axes:
  surge: {axis: 0, deadzone: 0.05}
  lateral: {axis: 1, deadzone: 0.05}
  yaw: {axis: 3, deadzone: 0.05}
buttons: {toggle_mode: 0, arm: 1, disarm: 2}
