name: default station-keeping
steps:
  - {name: hold, duration_s: 120, hold: here, heading_deg: here}
