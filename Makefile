# make demo: set up a virtual environment and solve a paper task on RobuTER/ULM.
# make test: set up the same environment and run lint, types and the test suite.
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test lint check-install clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/mmagents check-tasks
	$(BIN)/mmagents solve-target --task 3

lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/mypy

test: lint check-install
	$(BIN)/python -m pytest

clean:
	rm -rf $(VENV) build *.egg-info

# A plain (non-editable) install into a throw-away venv must give a working command.
check-install:
	rm -rf .install-check
	$(PYTHON) -m venv .install-check
	.install-check/bin/python -m pip install --quiet .
	cd /tmp && $(CURDIR)/.install-check/bin/mmagents inspect robuter_ulm > /dev/null
	cd /tmp && $(CURDIR)/.install-check/bin/mmagents check-tasks
	rm -rf .install-check
