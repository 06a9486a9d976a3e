"""Onboard sliding-mode autopilot for small marine vehicles (MAVLink companion computer)."""
