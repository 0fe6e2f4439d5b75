"""cocotb benches of the CPT cores against their host models."""
