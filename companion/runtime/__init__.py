"""The thin shell around the pure pieces: MAVLink link, clocks, output backends, logs, loop."""
