"""Bit-exact Python models of the motion cores (``hdl/motion``), independent of the gateware."""
