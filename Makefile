# treehop's two set-up commands: `make demo` (plan and fly the forest map headless) and `make test`.
# Each creates or reuses the virtual environment in .venv and installs what it needs.

PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.treehop-installed
RUN_DIR ?= runs/demo

.PHONY: demo test bench install

install: $(STAMP)

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/treehop-gcs fly maps/forest.txt --spawn-autopilot --speedup 20 --instance 0 --run-dir $(RUN_DIR)

test: $(STAMP)
	CI=true $(BIN)/python -m pytest
