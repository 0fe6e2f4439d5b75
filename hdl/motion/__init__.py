"""Motion cores of the platform FPGA: encoder decoding, local commutation, DAC and ADC interfaces."""
