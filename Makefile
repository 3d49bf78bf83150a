# make demo: set up a virtual environment and solve a paper task on RobuTER/ULM.
# make test: set up the same environment and run lint, types and the test suite.
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test lint check-install browser clean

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

test: lint check-install browser
	$(BIN)/python -m pytest

# The viewer's rendering test takes screenshots with Debian's headless Chromium.
browser:
	@command -v chromium >/dev/null 2>&1 || { \
	  if [ "$$(id -u)" = 0 ]; then \
	    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null; \
	  else echo "install Debian's chromium package (root needed) for tests/test_viz.py"; fi; }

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
