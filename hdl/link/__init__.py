"""Real-time link cores: transmitter, receiver and their parts."""
