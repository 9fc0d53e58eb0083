# treehop's two set-up commands: `make demo` (plan and fly the forest map headless) and `make test`
# (ruff, mypy, then every test tier);
# `make bench` runs every benchmark in tools/ with short settings (a few minutes).
# Each creates or reuses the virtual environment in .venv and installs what it needs.

PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.treehop-installed
RUN_DIR ?= runs/demo

.PHONY: demo test lint types pytest bench install bytecode

install: $(STAMP)

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

# Byte-compiled here, and again only what changed: where PYTHONDONTWRITEBYTECODE is set or the tree
# is read-only, every autopilot process (most sitl and compat tests start one) would otherwise compile
# its ~170 modules from source at start, a quarter of a second of CPU before its first heartbeat.
bytecode: $(STAMP)
	$(BIN)/python -m compileall -q -j 0 autopilot gcs sim sweep tools

demo: bytecode
	$(BIN)/treehop-gcs fly maps/forest.txt --spawn-autopilot --speedup 20 --instance 0 --run-dir $(RUN_DIR)

# Lint and type-check first: a style or type error fails the run before the slow tiers start.
# The tests run on TEST_WORKERS pytest-xdist workers (the sitl and compat tests mostly wait on sockets
# and simulated time, so one more worker than cores); tests that share a UDP port share a group and one
# worker (tests/udp_ports.py). Then the few marked `alone` (wall-clock throughput) run by themselves.
# TEST_WORKERS=0 runs the first part in one process too; TESTS picks folders or files: `make pytest TESTS=tests/unit`.
TEST_WORKERS ?= 3
TESTS ?= tests
NO_TESTS_SELECTED := 5

test: lint types pytest

lint: $(STAMP)
	$(BIN)/ruff check .

types: $(STAMP)
	$(BIN)/mypy

pytest: bytecode
	CI=true $(BIN)/python -m pytest -n $(TEST_WORKERS) --dist loadgroup -m "not alone" $(TESTS) || test $$? -eq $(NO_TESTS_SELECTED)
	CI=true $(BIN)/python -m pytest -m alone $(TESTS) || test $$? -eq $(NO_TESTS_SELECTED)

# Short settings: each benchmark once, small; the README lists the full runs. The link and flight
# benchmarks start real processes on their own instances (19, 39, 60+).
bench: $(STAMP)
	$(BIN)/python tools/bench_world.py --repeats 2
	$(BIN)/python tools/bench_sim.py --quick
	$(BIN)/python tools/bench_planner.py --quick --no-ompl --problems forest map4
	$(BIN)/python tools/bench_link.py --commands 50
	$(BIN)/python tools/bench_mission_link.py
	$(BIN)/python tools/bench_flight.py --maps maps/forest.txt --modes mission
	$(BIN)/python tools/bench_sweep.py --quick
