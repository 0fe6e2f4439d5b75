"""The platform FPGA's own cores (the watchdog); the design is composed in ``firmware/``."""
