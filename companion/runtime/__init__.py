"""The thin shell around the pure pieces: MAVLink link, clocks, output backends, logs, loop."""
import os

# MAVLink 2 from the first frame: overrides of channels 9-18, signing and the extensions need it,
# and pymavlink only switches on its own after it has heard a MAVLink 2 frame.
os.environ.setdefault("MAVLINK20", "1")
