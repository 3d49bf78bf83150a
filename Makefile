# make demo: set up a virtual environment and solve a paper task on RobuTER/ULM.
# make test: set up the same environment and run lint, types and the test suite.
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
# The demo needs the package alone; lint, tests and docs need every extra (the dev extra).
CORE_STAMP := $(VENV)/.installed-core
STAMP := $(VENV)/.installed

.PHONY: demo test lint check-install check-fallback browser prosody docs clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(CORE_STAMP): pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e .
	touch $(CORE_STAMP)

$(STAMP): pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	touch $(STAMP) $(CORE_STAMP)

demo: $(CORE_STAMP)
	@echo "== The paper's Table 2, recomputed on our RobuTER/ULM (f_Obj_Init, mm):"
	@$(BIN)/mmagents check-tasks
	@echo
	@echo "== The paper's Task 3 with its chosen footsteps {1, 5, 1}: fixed steps of 1 deg, 5 mm"
	@echo "   and 1 deg stop where no step improves, a few mm from the target (the paper's"
	@echo "   method as published; epsilon 1 mm):"
	@$(BIN)/mmagents solve-target --task 3
	@echo
	@echo "== The same task with exact footsteps: each agent moves straight to the minimum of"
	@echo "   f_Obj along its own axis, and the target is reached within epsilon:"
	@$(BIN)/mmagents solve-target --task 3 --footsteps exact

lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/mypy

test: lint check-install check-fallback browser prosody docs
	$(BIN)/python -m pytest

# The install where no C++ compiler is found (CXX names none): it still succeeds, says in
# one line that the Python agents will run, and the solver, pose and scene tests pass on
# that install (the tests copied out of the source tree, so that none of it is imported).
FALLBACK := .fallback-check
FALLBACK_TESTS := tests/test_solver.py tests/test_pose.py tests/test_scene.py tests/test_compiled.py
check-fallback:
	rm -rf $(FALLBACK)
	$(PYTHON) -m venv $(FALLBACK)
	@# From a copy of the tracked files: a build/ left by another install holds a built core.
	mkdir -p $(FALLBACK)/src && git ls-files -z | tar --null -T - -cf - | tar -xf - -C $(FALLBACK)/src
	cd $(FALLBACK)/src && CXX=no-such-compiler ../bin/python -m pip wheel -v --no-deps -w ../wheel . \
	  > ../build.log 2>&1 || { tail -20 ../build.log; exit 1; }
	grep -F "mmagents: no C++ compiler (no-such-compiler) found: the compiled core is not built, the Python agents will run" $(FALLBACK)/build.log
	$(FALLBACK)/bin/python -m pip install --quiet "$$(ls $(FALLBACK)/wheel/mmagents-*.whl)[test,viz]"
	mkdir $(FALLBACK)/run && cp -r tests $(FALLBACK)/run/
	cd $(FALLBACK)/run && ../bin/python -c "from mmagents.runtimes import compiled; \
	  assert not compiled.available() and 'not built' in compiled.WHY_NOT, compiled.WHY_NOT"
	cd $(FALLBACK)/run && ../bin/python -m pytest -q -p no:cacheprovider $(FALLBACK_TESTS)
	rm -rf $(FALLBACK)

# The documentation site, into docs/_build/html/: what the sources make (docs/generate.py:
# the CLI and API references, Figure 4 from a real trace, the study, the app's
# screenshots), then Sphinx with every warning an error (a broken internal link, a
# reference to nothing) and the notebooks executed (a failing cell fails the build).
docs: $(STAMP) browser
	$(BIN)/python docs/generate.py
	$(BIN)/python -m sphinx -W --keep-going -q -b html -d docs/_build/doctrees docs docs/_build/html
	@echo "docs: docs/_build/html/index.html"

# The viewer's rendering test and the app's page tests (Playwright, from the test extra)
# drive Debian's headless Chromium: Playwright's own browser download is not used.
browser:
	@command -v chromium >/dev/null 2>&1 || { \
	  if [ "$$(id -u)" = 0 ]; then \
	    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null; \
	  else echo "install Debian's chromium package (root needed) for tests/test_viz.py"; fi; }

# The agents' production XMPP server: Debian's Prosody (tests/test_prosody.py runs it).
# Installing the package must not start its own service (only our runs use it), and nothing
# else is touched: a policy-rc.d that refuses every start (exit 101) is in place during the
# install only, and removed after it. Where one already exists it is left alone, and the
# service the install may have started is stopped by its own name; no process is ever
# killed by a pattern (another Prosody on this machine is not ours).
POLICY_RC_D ?= /usr/sbin/policy-rc.d
prosody:
	@command -v prosody >/dev/null 2>&1 || { \
	  if [ "$$(id -u)" = 0 ]; then \
	    ours=; \
	    if [ ! -e "$(POLICY_RC_D)" ]; then \
	      ours=1; trap 'rm -f "$(POLICY_RC_D)"' EXIT INT TERM HUP; \
	      printf '#!/bin/sh\n# made by mmagents (make prosody) for one install: no service starts\nexit 101\n' > "$(POLICY_RC_D)"; \
	      chmod 755 "$(POLICY_RC_D)"; \
	    fi; \
	    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq prosody >/dev/null; \
	    status=$$?; \
	    if [ -n "$$ours" ]; then rm -f "$(POLICY_RC_D)"; \
	    else invoke-rc.d prosody stop >/dev/null 2>&1 || true; fi; \
	    exit $$status; \
	  else echo "install Debian's prosody package (root needed) for tests/test_prosody.py"; fi; }

clean:
	rm -rf $(VENV) build *.egg-info docs/_build docs/_generated

# A plain (non-editable) install into a throw-away venv must give a working command, from
# another folder and from this checkout's root (where ./mmagents/ must not shadow it).
check-install:
	rm -rf .install-check
	$(PYTHON) -m venv .install-check
	.install-check/bin/python -m pip install --quiet '.[app]'
	cd /tmp && $(CURDIR)/.install-check/bin/mmagents inspect robuter_ulm > /dev/null
	cd /tmp && $(CURDIR)/.install-check/bin/mmagents check-tasks
	.install-check/bin/mmagents solve-target --task 3 --html .install-check/task3.html
	test -s .install-check/task3.html
	cd /tmp && $(CURDIR)/.install-check/bin/mmagents app --help > /dev/null
	@# Where a compiler is, the install built the compiled core and it runs.
	if command -v $${CXX:-c++} >/dev/null 2>&1; then cd /tmp && $(CURDIR)/.install-check/bin/python -c \
	  "from mmagents.runtimes import compiled; assert compiled.available(), compiled.WHY_NOT"; fi
	cd /tmp && $(CURDIR)/.install-check/bin/python -c "from importlib.resources import files; \
	  assert all((files('mmagents.web') / 'static' / f).is_file() for f in ('index.html', 'app.js', 'app.css'))"
	rm -rf .install-check
