# Two targets make the quick start: `make demo` (the main job) and `make test`.
# Each creates .venv with Python 3.11 (or python3) and installs what it needs.
PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV   := .venv
BIN    := $(VENV)/bin

.PHONY: demo check test test-all bench bench-quick clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

# Core install: the package and its runtime dependencies.
$(VENV)/.core: pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e .
	touch $@

# Test install: pytest and hypothesis, ruff and mypy, torch's CPU build (the neural factor
# model's tests) and Ray (the sweep backend's tests).
$(VENV)/.test: $(VENV)/.core
	$(BIN)/python -m pip install --quiet torch==2.13.0
	$(BIN)/python -m pip install --quiet -e '.[test,neural,ray]'
	touch $@

demo: $(VENV)/.core
	$(BIN)/dcg run configs/pipeline.yaml

# Lint and type check (settings in pyproject.toml): ruff and mypy on every package, mypy strict
# on dcg/, the control code (pipeline/control/), synthesis and the simulator (pipeline/synthesis/,
# pipeline/sim/). `make test` runs them first.
check: $(VENV)/.test
	$(BIN)/ruff check dcg features train eval pipeline
	$(BIN)/mypy

test: check
	$(BIN)/python -m pytest -q

test-all: $(VENV)/.test
	$(BIN)/python -m pytest -q -m ''

bench: $(VENV)/.test
	$(BIN)/python -m bench

bench-quick: $(VENV)/.test
	$(BIN)/python -m bench --quick

clean:
	rm -rf $(VENV) .pytest_cache .mypy_cache .ruff_cache build *.egg-info
