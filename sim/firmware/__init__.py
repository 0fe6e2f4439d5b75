"""cocotb benches of the top-level designs (firmware/)."""
