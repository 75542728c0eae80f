# Entry points that README.md and CI call as they are.
VENV ?= .venv
PY := $(VENV)/bin/python
OUT ?= runs/example

.PHONY: setup test lint demo bench schema paper-check

setup: $(VENV)/.installed

$(VENV)/.installed: pyproject.toml
	python3 -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q torch==2.13.0  # the CPU wheel; first, so nothing pulls a CUDA build
	$(PY) -m pip install -q -e ".[dev]"
	touch $@

lint: setup
	$(VENV)/bin/ruff check lfdc tests bench
	$(VENV)/bin/ruff format --check lfdc tests bench
	$(VENV)/bin/mypy lfdc/dsl

test: lint
	$(PY) -m pytest

# The paper's tables in a few minutes, against the committed quick results (issue 21).
paper-check: setup
	$(PY) -m lfdc bench paper --quick --out runs/paper_quick --compare bench/results/paper_quick.json

demo: setup
	bash scripts/example.sh $(OUT)

bench: setup
	$(PY) bench/run_all.py

schema: setup
	$(VENV)/bin/lfdc schema -o lfdc/dsl/schema/task-v1.schema.json
