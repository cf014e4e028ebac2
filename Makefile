# Newcomer entry points: `make demo` (set up + run on the default scene) and `make test`.
PYTHON ?= python3
VENV ?= .venv
PY := $(VENV)/bin/python
OUT ?= out

.PHONY: demo test install lint bench eval release-test clean

$(VENV)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q -e '.[dev]'
	touch $@

install: $(VENV)/.installed

demo: install
	$(VENV)/bin/houseditto run --out $(OUT)
	@echo "open $(OUT)/viewer.html in a browser (offline); the twin is $(OUT)/scene.urdf"

test: install
	$(PY) -m pytest -q

lint: install
	$(VENV)/bin/ruff check src tests benchmarks examples

bench: install
	$(PY) benchmarks/sim_timing.py --out results/sim_timing.json
	$(PY) benchmarks/articulation_eval.py --out results/articulation_eval.json

eval: install
	$(VENV)/bin/houseditto eval --split val --out results/val

release-test: install  # the sealed test split: once per release, never while tuning (README "Evaluation protocol")
	$(VENV)/bin/houseditto eval --split test --out results/test

clean:
	rm -rf $(VENV) $(OUT) .pytest_cache .ruff_cache
