"""Contactless power transfer gateware: buffer controller (platform) and
primary selector (ground). Models: :mod:`host.cpt`."""
