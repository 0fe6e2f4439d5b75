"""The layering rules of the repository, enforced.

``host/`` is the independent reference the gateware is held against: it
imports neither Amaranth nor the gateware. ``hdl/`` imports no host model.
``contract/`` (shared contracts) imports neither side. Each check imports
every module of a package in a fresh interpreter and looks at what came in.
"""

import subprocess
import sys

import pytest

from mlcms import ROOT

SCRIPT = """
import importlib, pkgutil, sys
package = importlib.import_module({package!r})
for info in pkgutil.walk_packages(package.__path__, {package!r} + "."):
    if not info.name.endswith(".__main__"):   # a program: importing it runs it
        importlib.import_module(info.name)
bad = sorted(m for m in sys.modules if m.split(".")[0] in {forbidden!r})
print(",".join(bad))
"""


@pytest.mark.parametrize("package, forbidden", [
    ("host", ("amaranth", "hdl", "firmware", "sim", "mlcms")),
    ("hdl", ("host", "firmware", "sim", "mlcms")),
    ("contract", ("amaranth", "hdl", "host", "firmware", "sim", "mlcms")),
])
def test_package_does_not_import(package, forbidden):
    p = subprocess.run([sys.executable, "-c", SCRIPT.format(package=package, forbidden=set(forbidden))],
                       capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert p.returncode == 0, p.stderr[-2000:]
    assert p.stdout.strip() == "", f"importing {package} imported {p.stdout.strip()}"


def test_the_check_sees_a_forbidden_import():
    # the mutant: a module of host that imports amaranth must be caught
    code = SCRIPT.format(package="host", forbidden={"amaranth"}) + "\n"
    p = subprocess.run([sys.executable, "-c", "import amaranth\n" + code], capture_output=True,
                       text=True, cwd=ROOT)
    assert "amaranth" in p.stdout
