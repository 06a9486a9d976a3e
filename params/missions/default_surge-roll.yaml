# surge-roll (seed 000's AUV; ArduSub's Vectored frame through its forward and roll axes):
# a 0.5 m/s surge step, then a 10 deg/s roll rate held for one revolution (36 s) at that speed,
# then back to level flight.  Issue 11's targets: surge within 3 %, roll rate within 10 %.
name: default surge-roll
steps:
  - {name: surge step, duration_s: 30, surge_m_s: 0.5, roll_rate_deg_s: 0}
  - {name: roll 10 deg/s, duration_s: 36, surge_m_s: 0.5, roll_rate_deg_s: 10}
  - {name: roll stop, duration_s: 20, surge_m_s: 0.5, roll_rate_deg_s: 0}
