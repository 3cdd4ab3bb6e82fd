# The two commands a newcomer runs: `make demo` and `make test`. Both create .venv if missing
# and install what they need into it (PyPI only).
PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
DYNSIMP := $(VENV)/bin/dynsimp

.PHONY: demo test lint bench docs clean fuzz

$(PY):
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip

$(VENV)/.installed: pyproject.toml | $(PY)
	$(PY) -m pip install -q -e .
	@touch $@

$(VENV)/.installed-test: pyproject.toml $(VENV)/.installed
	$(PY) -m pip install -q -e '.[test]'
	@touch $@

# The whole method on the seed's 3-link arm: the model, its analytic GIM, the invariant design
# (verified over 10,000 configurations) written to out/.
demo: $(VENV)/.installed
	$(DYNSIMP) info saha3
	$(DYNSIMP) analyze saha3
	$(DYNSIMP) simplify saha3 --goal invariant --out out/saha3-invariant.urdf --force

lint: $(VENV)/.installed-test
	$(PY) -m ruff check src tests benchmarks docs/scripts

test: lint
	$(PY) -m pytest

# The fuzz tests of hostile input (tests/test_fuzz.py) with many more examples than `make test` runs.
fuzz: $(VENV)/.installed-test
	DYNSIMP_FUZZ=long $(PY) -m pytest tests/test_fuzz.py tests/test_hostile.py -p no:cacheprovider

bench: $(VENV)/.installed-test
	$(PY) benchmarks/bench_dynamics.py
	$(PY) benchmarks/bench_analysis.py

clean:
	rm -rf $(VENV) build dist src/*.egg-info .pytest_cache .ruff_cache
	find . -name __pycache__ -type d -prune -exec rm -rf {} +
