"""Command line and build orchestration of the MLCMS project.

This package is the only place, besides ``firmware/``, that may import both the
gateware (``hdl``, ``firmware``) and the host models (``host``).
"""

from pathlib import Path

#: Root of the source tree (the folder holding ``pyproject.toml``).
ROOT = Path(__file__).resolve().parent.parent

#: Every generated file goes below this folder; nothing in it is committed.
BUILD = ROOT / "build"
