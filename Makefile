# Two commands: `make demo` (the main job) and `make test` (lint, format and type checks, the perception's
# kernels compiled once into numba's cache, then the suite on two workers).
# Each creates and fills the virtual environment when it is missing.
PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python

.PHONY: demo test eval bench clean

# the virtual environment with pip and the CPU build of torch, installed first so that
# Stable-Baselines3 does not pull a CUDA build
$(VENV)/.base:
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet torch==2.13.0
	touch $@

# what `make demo` needs: the package with the [train] (learned policies) and [video] (MP4) extras
$(VENV)/.demo: pyproject.toml | $(VENV)/.base
	$(PY) -m pip install --quiet -e ".[train,video]"
	touch $@

# what `make test` needs: every extra and the test tools
$(VENV)/.installed: pyproject.toml | $(VENV)/.base
	$(PY) -m pip install --quiet -e ".[all,test]"
	touch $@ $(VENV)/.demo

demo: $(VENV)/.demo
	$(VENV)/bin/selfdisc demo

# what `make test` lints, format-checks and type-checks (settings in pyproject.toml): the whole repository
CHECKED ?= selfdisc_gym wrappers agents tests examples benchmarks $(wildcard scripts)

test: $(VENV)/.installed
	$(VENV)/bin/ruff check $(CHECKED)
	$(VENV)/bin/ruff format --check $(CHECKED)
	$(VENV)/bin/mypy $(CHECKED)
	$(PY) -c "from selfdisc_gym.wrappers.jit import warm_up; print(f'perception kernels: {warm_up():.1f} s of CPU')"
	$(PY) -m pytest -q -n 2 --dist worksteal

eval: $(VENV)/.installed  # --ray needs the [ray] extra
	$(VENV)/bin/selfdisc eval --out docs --scenes paper-1..paper-10 --suite proc-test \
		--suite-policy oracle,random-reach,systematic,slot-clone \
		--policy naive,random,random-reach,oracle,systematic,slot-clone --report-name RESULTS.md \
		--notes docs/results_notes.md --ray

bench: $(VENV)/.installed
	$(PY) benchmarks/env_speed.py
	$(PY) benchmarks/perception_speed.py
	$(PY) benchmarks/eval_scaling.py

clean:
	rm -rf $(VENV) build *.egg-info
