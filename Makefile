# The two entry points of the README. Each sets up its own virtual
# environment from the pinned packages in pyproject.toml on first use.
PYTHON ?= python3
VENV   := .venv
STAMP  := $(VENV)/.installed-$(shell cksum pyproject.toml | cut -d' ' -f1)

.PHONY: build test bench clean

$(STAMP): pyproject.toml
	@command -v $(PYTHON) >/dev/null || { echo "error: $(PYTHON) not found (Python 3.11+ is needed)"; exit 1; }
	$(PYTHON) -c 'import sys; sys.exit(0 if sys.version_info >= (3, 11) else "error: Python 3.11+ is needed")'
	$(PYTHON) -m venv $(VENV)
	$(VENV)/bin/python -m pip install --quiet --disable-pip-version-check -e '.[test]'
	rm -f $(VENV)/.installed-*
	touch $(STAMP)

build: $(STAMP)
	$(VENV)/bin/mlcms build

test: $(STAMP)
	$(VENV)/bin/python -m pytest -n 2 --dist loadgroup

bench: $(STAMP)
	$(VENV)/bin/mlcms bench all --quick

clean:
	rm -rf build
