"""Simulated marine vehicles and a MAVLink autopilot that behaves like ArduPilot."""
