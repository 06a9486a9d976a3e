"""What imports both sides: the companion (``companion``) and the simulator (``sitl``).

``companion demo`` (``demo.py``) and ``companion bench`` (``bench.py``) start the bundled SITL as
a process (``sitl_process.py``) and drive the real companion against it.  ``companion`` itself
never imports ``sitl`` nor this package (its CLI loads these two commands lazily), so the boat's
install runs without the simulator.
"""
