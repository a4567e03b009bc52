# Two commands do all the set-up on a fresh Debian 12 machine (make is not needed for them):
#   sh bootstrap.sh demo   installs everything and runs the default triaxial test (configs/demo.yaml)
#   sh bootstrap.sh test   installs everything and runs the test suite
# bootstrap.sh installs LIGGGHTS, YADE and Debian's python3 (apt-get, only what is missing),
# builds .venv with /usr/bin/python3 and pip-installs ctt into it; the targets below use
# that .venv's python. Each target installs first (a no-op when everything is there).
PYTHON := .venv/bin/python
BOOTSTRAP := sh bootstrap.sh

.PHONY: setup setup-test demo test test-fast smoke bench validate-diagnose validate-seeds

setup:
	$(BOOTSTRAP) setup

setup-test:
	$(BOOTSTRAP) setup-test

demo:
	$(BOOTSTRAP) demo

test:
	$(BOOTSTRAP) test

test-fast:
	$(BOOTSTRAP) test -m "not solver"

smoke: setup
	$(PYTHON) -m orchestrator.cli run configs/smoke.yaml

bench: setup
	$(PYTHON) bench/bench_liggghts.py
	$(PYTHON) bench/bench_yade.py

# ctt diagnose: the full hidden-effect matrix (every usable library effect at two strengths, null
# cases, effects left out of the library) on the smoke sample; prints named against true effects
# and writes docs/validation/diagnosis-matrix.md (stamped with the commit, date and machine).
validate-diagnose: setup
	$(PYTHON) -m orchestrator.diagnose.matrix --out runs/validate-diagnose --write-docs

# The papers at their own scale (hours): each paper's series in both engines on three packings,
# plus a half-rate check; resumable (a rerun starts only what has not finished). Writes
# docs/validation/seeds.md from whatever has finished; `--page-only` rewrites it without running.
validate-seeds: setup
	$(PYTHON) bench/validate_seeds.py
