"""cocotb benches: each drives the Verilog the build emits and compares it
with the bit-exact models in ``host/``."""
