"""The thin shell around the pure pieces: MAVLink link, clocks, telemetry decoding, preflight,
engage/transfer, scheduler, output backends, logs, and the ``Companion`` that wires them.

Importing it changes nothing in the process (no environment variables): the link chooses
MAVLink 2 per connection (``link.use_mavlink2``)."""
