# Two commands do all the set-up on a fresh Debian machine:
#   make demo   installs everything and runs the default triaxial test (configs/demo.yaml)
#   make test   installs everything and runs the test suite
SUDO := $(shell [ "$$(id -u)" = "0" ] || echo sudo)
PYTHON ?= python3
PIP := $(PYTHON) -m pip

.PHONY: setup solvers python demo test test-fast bench smoke

# Both DEM engines from Debian: LIGGGHTS (liggghts -in deck) and YADE (yade -n -x script.py).
SOLVER_PACKAGES := liggghts yade

solvers:
	@missing=""; for p in $(SOLVER_PACKAGES); do command -v $$p >/dev/null 2>&1 || missing="$$missing $$p"; done; \
	if [ -n "$$missing" ]; then $(SUDO) apt-get update && DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install -y $$missing; fi

python:
	$(PIP) install --quiet -e '.[test]'

setup: solvers python

demo: setup
	$(PYTHON) -m orchestrator.cli run configs/demo.yaml

smoke: setup
	$(PYTHON) -m orchestrator.cli run configs/smoke.yaml

test: setup
	$(PYTHON) -m pytest -q

test-fast: python
	$(PYTHON) -m pytest -q -m "not solver"

bench: setup
	$(PYTHON) bench/bench_liggghts.py
	$(PYTHON) bench/bench_yade.py

# ctt diagnose: the full hidden-effect matrix (every usable library effect at two strengths, null
# cases, effects left out of the library) on the smoke sample; prints named against true effects.
.PHONY: validate-diagnose
validate-diagnose: setup
	$(PYTHON) -m orchestrator.diagnose.validate --out runs/validate-diagnose
