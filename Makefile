# make test: create .venv, install the project with its test, ray and sim2sim extras, run ruff and the fast tier.
# make test-slow: the slow tier (marker slow: every recipe end to end, scenario figures, Ray, kill tests).
# make train: meta-SAC at the quick preset (recipes/meta_sac.py), results in runs/<run>/.
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: test test-slow train lint bench clean

$(STAMP): pyproject.toml Makefile
	python3 -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	# A CPU build of torch first: on these machines this wheel is local. Never a CUDA build.
	$(PY) -m pip install -q torch==2.13.0
	$(PY) -m pip install -q -e '.[test,ray,sim2sim]'
	touch $(STAMP)

test: $(STAMP)
	$(PY) -m ruff check pipeline modules transforms recipes tests
	# One worker per core, at most 8 (each holds torch and pybullet, ~2.5 GB); a file stays in one worker.
	$(PY) -m pytest -q -n auto --maxprocesses 8 --dist loadfile -m "not slow"

test-slow: $(STAMP)
	$(PY) -m pytest -q -n auto --maxprocesses 8 --dist loadfile -m slow

train: $(STAMP)
	$(PY) recipes/meta_sac.py --preset quick

lint: $(STAMP)
	$(PY) -m ruff check pipeline modules transforms recipes tests

bench: $(STAMP)
	mkdir -p runs
	$(PY) -m pipeline.bench env --json runs/bench-env.json
	$(PY) -m pipeline.bench update --json runs/bench-update.json
	$(PY) -m pipeline.bench loop --json runs/bench-loop.json

clean:
	rm -rf $(VENV) runs .pytest_cache
