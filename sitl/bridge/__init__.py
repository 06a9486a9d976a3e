"""``sitl bridge``: our plant as the physics of the REAL ArduPilot SITL firmware, through its
JSON backend (``--model JSON:127.0.0.1``, ArduPilot's ``libraries/SITL/examples/JSON/readme.md``).

Layers: ``protocol`` (the servo datagram in, the JSON state out: bytes only), ``lockstep``
(which frame steps the plant, which repeats, which resets: pure), ``plant`` (the ``Vessel``
behind SERVOn outputs, the IMU's view of it: pure), ``server`` (the UDP socket, signals, log).
"""
