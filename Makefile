# The two commands a newcomer runs: `make demo` and `make test`. Both create .venv if missing
# and install what they need into it (PyPI only).
PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
DYNSIMP := $(VENV)/bin/dynsimp

.PHONY: demo test lint bench docs clean browser fuzz

$(PY):
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip

$(VENV)/.installed: pyproject.toml | $(PY)
	$(PY) -m pip install -q -e .
	@touch $@

$(VENV)/.installed-test: pyproject.toml $(VENV)/.installed
	$(PY) -m pip install -q -e '.[test]'
	@touch $@

# the fix `dynsimp simplify saha3 --goal invariant` proves: a2 = 0, and room behind joint 3
SAHA3_FIX := --kinematics a2=0 --envelope 3:box:0.895,0.525,0.525:-0.4125,0,0:0,0,0

# The whole method on the seed's 3-link arm: the model, its analytic GIM, the invariant design
# (verified over 10,000 configurations) written to out/.
demo: $(VENV)/.installed
	$(DYNSIMP) info saha3
	$(DYNSIMP) analyze saha3
	@echo "== invariant within the default envelopes, each changed link keeping half its body: infeasible, and the fixes proved"
	$(DYNSIMP) simplify saha3 --goal invariant
	@echo "== the fix applied (a2 = 0, room behind joint 3): a verified design that keeps link 3's structure, written to out/"
	$(DYNSIMP) simplify saha3 --goal invariant $(SAHA3_FIX) --out out/saha3-invariant.urdf --force
	$(DYNSIMP) report saha3 --goal invariant $(SAHA3_FIX) --out out/saha3-report.html --force

lint: $(VENV)/.installed-test
	$(PY) -m ruff check src tests benchmarks docs/scripts
	$(VENV)/bin/lint-imports  # the layers of docs/architecture.md ([tool.importlinter] in pyproject.toml)

test: lint
	$(PY) -m pytest
test: browser

# Headless Chromium for the report's browser tests (Debian's package, driven by Playwright from
# the test extras; no browser download). Installed with apt when missing (as root or with sudo);
# elsewhere point DYNSIMP_CHROMIUM at a Chromium or Chrome binary.
CHROMIUM ?= $(or $(DYNSIMP_CHROMIUM),/usr/bin/chromium)
browser:
	@test -x "$(CHROMIUM)" || { \
	  echo "installing chromium for the report's browser tests (apt-get)"; \
	  if [ "$$(id -u)" = 0 ]; then SUDO=; else SUDO=sudo; fi; \
	  $$SUDO apt-get update -q && $$SUDO apt-get install -y -q chromium; }

# The fuzz tests of hostile input (tests/test_fuzz.py) with many more examples than `make test` runs.
fuzz: $(VENV)/.installed-test
	DYNSIMP_FUZZ=long $(PY) -m pytest tests/test_fuzz.py tests/test_hostile.py -p no:cacheprovider

bench: $(VENV)/.installed-test
	$(PY) benchmarks/bench_dynamics.py
	$(PY) benchmarks/bench_analysis.py
	$(PY) benchmarks/bench_codegen.py

clean:
	rm -rf $(VENV) build dist src/*.egg-info .pytest_cache .ruff_cache
	find . -name __pycache__ -type d -prune -exec rm -rf {} +
