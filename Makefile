# Set-up is part of every target: a fresh clone needs only `make demo` or `make test`.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: demo test lint bench pictures clean blender-env

# Blender's Python module (bpy) for `lamella.render.blender` (Cycles renders), in its own venv:
# bpy pins its own numpy and must not share .venv. 5.0.1 is a cp311 wheel of ~370 MB.
BLENDER_VENV  := .venv-blender
BLENDER_STAMP := $(BLENDER_VENV)/.installed
BPY_VERSION   ?= 5.0.1

$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test]'
	touch $(STAMP)

$(BLENDER_STAMP):
	test -x $(BLENDER_VENV)/bin/python || $(PYTHON) -m venv $(BLENDER_VENV)
	$(BLENDER_VENV)/bin/python -m pip install --quiet --upgrade pip
	$(BLENDER_VENV)/bin/python -m pip install --quiet 'bpy==$(BPY_VERSION)' numpy
	touch $(BLENDER_STAMP)

blender-env: $(BLENDER_STAMP)

demo: $(STAMP)
	$(VENV)/bin/lamella demo

lint: $(STAMP)
	$(VENV)/bin/ruff check src tests benchmarks

# The Cycles tests render with bpy from $(BLENDER_VENV): make test installs it (about 20 s).
# pytest-xdist runs the tests on every core (-n auto): 14 min instead of 27 on 2 cores.
test: $(STAMP) $(BLENDER_STAMP) lint
	$(PY) -m pytest -n auto

bench: $(STAMP)
	$(PY) benchmarks/bench_core.py --out benchmarks/results/bench_core.json
	$(PY) benchmarks/bench_step.py --out benchmarks/results/bench_step.json
	$(PY) benchmarks/bench_render.py --out benchmarks/results/bench_render.json

pictures: $(STAMP)
	$(PY) -m lamella.gallery docs/images

clean:
	rm -rf $(VENV) $(BLENDER_VENV) build src/*.egg-info .pytest_cache
