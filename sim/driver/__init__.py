"""cocotb benches of the host driver (``host/driver``) against the simulated ground design."""
