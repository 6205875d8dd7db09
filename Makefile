# Two commands: `make demo` (the main job) and `make test` (lint, format and type checks, then the suite).
# Each creates and fills the virtual environment when it is missing.
PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python

.PHONY: demo test eval bench clean

$(VENV)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	# CPU build of torch first, so Stable-Baselines3 does not pull a CUDA build
	$(PY) -m pip install --quiet torch==2.13.0
	$(PY) -m pip install --quiet -e ".[test]"
	touch $@

demo: $(VENV)/.installed
	$(VENV)/bin/selfdisc demo

# what `make test` lints, format-checks and type-checks (settings in pyproject.toml)
CHECKED ?= agents tests/agents tests/conftest.py examples benchmarks

test: $(VENV)/.installed
	$(VENV)/bin/ruff check $(CHECKED)
	$(VENV)/bin/ruff format --check $(CHECKED)
	$(VENV)/bin/mypy $(CHECKED)
	$(PY) -m pytest -q

eval: $(VENV)/.installed
	$(VENV)/bin/selfdisc eval --out docs --seeds 3 --report-name RESULTS.md --notes docs/results_notes.md \
		--policy naive,random,random-reach,ppo-reach

bench: $(VENV)/.installed
	$(PY) benchmarks/env_speed.py
	$(PY) benchmarks/perception_speed.py

clean:
	rm -rf $(VENV) build *.egg-info
