"""An autopilot that answers over MAVLink as ArduPilot Rover (boat frame) or ArduSub does.

Pure pieces (no sockets, no clock reads): parameters, RC input with overrides, output
mixing, stream scheduling, missions, sensors.  ``core.Autopilot`` ties them together and is
driven by ``sitl.run`` with sim time.
"""
