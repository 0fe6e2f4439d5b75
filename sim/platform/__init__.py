"""Benches and proofs of the platform FPGA's own cores."""
