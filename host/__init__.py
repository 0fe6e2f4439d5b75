"""Host side: bit-exact models of every core, the planar actuator and CPT
models, channel models and the driver for the ground FPGA.

Nothing here imports ``hdl``, ``firmware`` or ``sim``: the models are the
independent reference the gateware is held against.
"""
