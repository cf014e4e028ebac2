# Newcomer entry points: `make demo` (set up + run on the default scene) and `make test`.
PYTHON ?= python3
VENV ?= .venv
PY := $(VENV)/bin/python
OUT ?= out

.PHONY: demo test install lint bench clean

$(VENV)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q -e '.[dev]'
	touch $@

install: $(VENV)/.installed

demo: install
	$(VENV)/bin/houseditto scene --seed 0 --out $(OUT)/scene
	$(VENV)/bin/houseditto scan $(OUT)/scene --out $(OUT)/scan.npz
	$(VENV)/bin/houseditto view $(OUT)/scan.npz --out $(OUT)/scan.html
	@echo "open $(OUT)/scan.html in a browser"

test: install
	$(PY) -m pytest -q

lint: install
	$(VENV)/bin/ruff check src tests benchmarks

bench: install
	$(PY) benchmarks/sim_timing.py --out results/sim_timing.json

clean:
	rm -rf $(VENV) $(OUT) .pytest_cache .ruff_cache
