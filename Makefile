# The two commands of the README. Each creates its own virtual environment (.venv) with Python 3.11
# and installs the package (and its native plugin, where a C++17 compiler is present) from PyPI,
# again only when setup.py, pyproject.toml or a package or plugin source changed (the stamp $(STAMP)).
# pytest runs from .venv/bin so the installed package (with the compiled plugin) is the one tested.
# `test` also builds and runs the plugin's C++ tests (plugin/tests, with the LJ kernel's in plugin/tests/lj).
PYTHON ?= python3.11
VENV ?= .venv
OUT ?= runs/default

# What an install depends on: a change to any of these reinstalls, nothing else does.
SOURCES := setup.py pyproject.toml $(shell find openmm_mpc plugin -type f \( -name '*.py' -o -name '*.cpp' \
             -o -name '*.h' -o -name '*.i' -o -name '*.cc' -o -name '*.csv' \) -not -path '*/tests/*' 2>/dev/null)
STAMP := $(VENV)/.installed

.PHONY: install run test

install: $(STAMP)

$(STAMP): $(SOURCES)
	test -x $(VENV)/bin/python || $(PYTHON) -m venv $(VENV)
	$(VENV)/bin/python -m pip install --quiet ".[test]"
	touch $(STAMP)

run: install
	$(VENV)/bin/openmm-mpc run --out $(OUT)

test: install
	$(MAKE) -C plugin/tests -j2 test PYTHON=$(abspath $(VENV))/bin/python \
	    OPENMM=$$($(VENV)/bin/python -c "import os, openmm; print(os.path.join(os.path.dirname(os.path.dirname(openmm.__file__)), 'OpenMM.libs'))")
	$(VENV)/bin/pytest -q -p no:cacheprovider tests
