name: default surge-heading
steps:
  - {name: surge step, duration_s: 60, surge_m_s: 2.0, heading_deg: here}
  - {name: heading +90, duration_s: 40, surge_m_s: 2.0, heading_deg: 90}
  - {name: heading 0, duration_s: 40, surge_m_s: 2.0, heading_deg: 0}
