# The two commands of the README. Each creates its own virtual environment (.venv) with Python 3.11
# and installs the package (and its native plugin, where a C++17 compiler is present) from PyPI.
# pytest runs from .venv/bin so the installed package (with the compiled plugin) is the one tested.
PYTHON ?= python3.11
VENV ?= .venv
OUT ?= runs/default

.PHONY: install run test

install:
	$(PYTHON) -m venv $(VENV)
	$(VENV)/bin/python -m pip install --quiet ".[test]"

run: install
	$(VENV)/bin/openmm-mpc run --out $(OUT)

test: install
	$(VENV)/bin/pytest -q -p no:cacheprovider tests
