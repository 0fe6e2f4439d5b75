"""The two FPGA designs, ground and platform, built from the ``hdl`` cores.

This is the only place where cores of different subsystems meet. The board
builds (Verilog and bitstreams through YoWASP) land here with the firmware
work; until then ``mlcms build`` emits and sizes each core on its own.
"""
