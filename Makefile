# Each target sets up its own virtual environment (.venv) the first time, then runs.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
RAY := $(VENV)/.ray-installed

.PHONY: demo test test-quick lint bench bench-quick clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[dev]'
	touch $(STAMP)

# the optional Ray extra, for the test that runs trials on a local Ray cluster
$(RAY): $(STAMP)
	$(BIN)/pip install --quiet -e '.[ray]'
	touch $(RAY)

demo: $(STAMP)
	$(BIN)/taskmatrix demo vacuum --robot talos

lint: $(STAMP)
	$(BIN)/ruff check src tests bench
	$(BIN)/mypy
	$(BIN)/lint-imports

test: lint $(RAY)
	bash scripts/ensure_chromium.sh || echo "make: no Chromium or Graphviz: browser tests skip (fail under CI)" >&2
	$(BIN)/python -m taskmatrix.skills.pinocchio.warm
	$(BIN)/pytest -n 2 --dist loadfile --durations=15

test-quick: lint
	bash scripts/ensure_chromium.sh || echo "make: no Chromium or Graphviz: browser tests skip" >&2
	$(BIN)/python -m taskmatrix.skills.pinocchio.warm
	$(BIN)/pytest -n 2 --dist loadfile -m "not slow"

bench: $(STAMP)
	$(BIN)/taskmatrix bench

bench-quick: $(STAMP)
	$(BIN)/taskmatrix bench --quick

clean:
	rm -rf $(VENV) .pytest_cache .mypy_cache .ruff_cache
