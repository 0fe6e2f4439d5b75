"""Models of the platform FPGA's own cores (the watchdog)."""
