# Two commands do all set-up on a fresh machine: `make run` and `make test`.
# The virtualenv is rebuilt only when a requirements or constraints file changes.
SHELL := /bin/bash
PYTHON ?= python3.11
VENV := .venv
PY := $(VENV)/bin/python
PIP := $(PY) -m pip --disable-pip-version-check
STAMP := $(VENV)/.core-installed

# The test and run environment: sim-time message fields are float-checked, DDS stays on this host.
export ROS_PYTHON_CHECK_FIELDS := 1
export ROS_AUTOMATIC_DISCOVERY_RANGE ?= LOCALHOST

.PHONY: all venv run test test-fast docs bench validate clean clean-cache constraints browser

all: venv

$(VENV)/bin/python:
	$(PYTHON) -m venv $(VENV)

$(STAMP): requirements.txt constraints.txt pyproject.toml | $(VENV)/bin/python
	$(PIP) install -q -c constraints.txt -r requirements.txt
	$(PIP) install -q --no-build-isolation --no-deps -e .
	touch $@

-include mk/*.mk

venv: $(STAMP) $(EXTRA_STAMPS)

run: venv
	$(RUN_COMMAND)

RUN_COMMAND ?= $(VENV)/bin/ffr-sim validate --plots out/validation --json out/validation/validation.json

test: venv browser
	$(PY) -m pytest -q --durations=25 test; rc=$$?; if [ $$rc -eq 5 ]; then echo "no tests collected"; exit 1; fi; exit $$rc

# The HTML report test opens report.html in Debian's headless chromium, driven by the pinned
# playwright (never a downloaded browser): installed with apt when missing and this is root (CI);
# otherwise the test is skipped and says how to install it.
browser:
	@command -v chromium >/dev/null || { \
	  if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null; then \
	    echo "installing chromium (apt) for the HTML report test"; \
	    apt-get install -y -q chromium >/dev/null 2>&1 || { apt-get update -q >/dev/null 2>&1 && \
	      apt-get install -y -q chromium >/dev/null 2>&1; } || echo "apt-get install chromium failed: the browser test will be skipped"; \
	  else echo "chromium is missing (as root: apt-get install -y chromium): the browser test will be skipped"; fi; }

# The fast tier: unit tests and physics truths without ROS processes (test/conftest.py), < 1 min.
test-fast: venv
	$(PY) -m pytest -q -m "not ros and not slow" test

# docs/parameters.md is generated from the schema (src/ffr/schema); a test fails when it is stale.
docs: $(STAMP)
	$(PY) -m ffr.schema markdown > docs/parameters.md

bench: venv
	$(PY) bench/run_all.py

validate: venv
	$(VENV)/bin/ffr-sim validate

# Regenerate constraints.txt from the installed *.dist-info distributions only (pip freeze of a
# ROS-wheel venv lists egg-info stand-ins that cannot be reinstalled).
constraints: venv
	$(PY) tools/freeze_constraints.py > constraints.txt

# numba keeps compiled kernels in __pycache__; it does not notice edits to functions it inlined
# from another module, so clear the cache after changing src/ffr/geometry/rotations.py or src/ffr/engine/kernels.py.
clean-cache:
	find src -name '*.nbi' -delete -o -name '*.nbc' -delete

clean: clean-cache
	rm -rf $(VENV) build
