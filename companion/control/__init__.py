"""Pure sliding-mode controllers: (measurement, set-point, model terms, gains, internal, dt) ->
(command, internal, diagnostics).  No I/O, no clock."""
