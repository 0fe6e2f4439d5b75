"""Tests of the platform FPGA's own cores."""
