"""Bit-exact Python models of the ground cores (``hdl/ground``): the UART's 8N1
frames, the register protocol's frames and the register file's behaviour.
Independent of the gateware; the host driver builds on them."""
