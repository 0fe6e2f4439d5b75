"""Closed-loop wireless motion control of the manipulator's rotary axis (thesis ch. 6.3).

- :mod:`.plant`: the rotary motor and arm, the current amplifier, the encoder.
- :mod:`.pid`: the thesis' PID (30 Hz, 46 deg, 15 dB wired), tuned and discretised.
- :mod:`.linktiming`: the two links at packet level (latch, air time, decode,
  loss), free-running or triggered by the controller.
- :mod:`.loop`: the event-driven loop, one configuration at a time.
- :mod:`.analysis`: margins, Nyquist, FRF estimation, spectra.
- :mod:`.study`: the thesis' experiments and the cures.

See ``docs/control.md``. Nothing here imports ``hdl`` or amaranth.
"""
