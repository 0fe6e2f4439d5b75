"""Cores of the ground FPGA design: the UART and the register file over it (``docs/regmap.md``)."""
