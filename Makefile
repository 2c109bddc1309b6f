# One set-up path for quadflight. Every target is idempotent: stamps in .venv record what was
# done, and make redoes a step only when its inputs changed.
#   make setup   create .venv, install the packages and dependencies, build the interface
#                packages (quad_msgs, tf2_msgs, crazyflie_interfaces)
#   make demo    set up if needed, then fly the default world, record it and write the report
#                (a new out/flight-<time>/ each run; DEMO_ARGS passes other quad-fly options)
#   make test    set up if needed, then run the whole test suite (the fast tiers on every core,
#                then the whole-graph tier alone; PYTEST_ARGS is passed to both)
#   make bench   set up if needed, build .venv-rotorpy (rotorpy from PyPI, the baseline of the
#                rotorpy comparisons; no torch), then run every benchmark with it to the end
#                (figures and ratios go to benchmarks/results/, emptied first), then
#                bench-compare; non-zero when a benchmark could not measure or a ratio fell
#   make bench-compare  hold benchmarks/results/ against benchmarks/reference_ratios.json:
#                names every ratio that fell by more than 15 % and every missing result

PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
PIP := $(PY) -m pip --disable-pip-version-check --quiet
DEPS_STAMP := $(VENV)/.stamp-deps
MSGS_STAMP := $(VENV)/.stamp-msgs
# The CMake interface packages under src/, built into the venv in this order.
MSG_PACKAGES := quad_msgs tf2_msgs crazyflie_interfaces
MSG_SOURCES := $(foreach p,$(MSG_PACKAGES),$(wildcard src/$(p)/msg/*.msg src/$(p)/srv/*.srv) \
	src/$(p)/CMakeLists.txt src/$(p)/package.xml)
ROTORPY_VENV := .venv-rotorpy
ROTORPY_VERSION := 3.0.0
# numba too: benchmarks/robustness.py runs the project's controller (quad_control.kernels) in
# rotorpy's plant, in rotorpy's interpreter.
ROTORPY_STAMP := $(ROTORPY_VENV)/.stamp-rotorpy-$(ROTORPY_VERSION)-numba
DEMO_ARGS ?= --record
PYTEST_ARGS ?=
TEST_WORKERS ?= $(shell nproc 2>/dev/null || echo 2)

.PHONY: setup demo test bench bench-compare lint clean

setup: $(MSGS_STAMP)

$(PY):
	$(PYTHON) -m venv $(VENV)

$(DEPS_STAMP): pyproject.toml | $(PY)
	$(PIP) install -e '.[test,msgs-build]'
	touch $@

$(MSGS_STAMP): $(DEPS_STAMP) $(MSG_SOURCES) tools/build_msgs.sh tools/patch_cmake_includes.py
	tools/build_msgs.sh $(VENV) $(MSG_PACKAGES)
	touch $@

demo: setup
	$(VENV)/bin/quad-fly $(DEMO_ARGS)

# The fast tiers (cores, nodes on private contexts, pages without flights) on TEST_WORKERS
# processes; then the whole-graph tests, one at a time: those that only sim time paces
# (lock-step), then those the wall clock times (real time, Ctrl-C, a hang timeout, Ray: marked
# wall_clock). Two flights at a time gained nothing (each keeps about a core busy) and starved
# the recorder and the swarm's first plans. Every tier always runs; exit code 5 (PYTEST_ARGS
# selected nothing in a tier) is no failure.
test: setup
	@status=0; \
	for tier in '-m "not graph" -n $(TEST_WORKERS)' '-m "graph and not wall_clock"' \
			'-m "graph and wall_clock"'; do \
		echo "== pytest $$tier $(PYTEST_ARGS)"; \
		eval $(PY) -m pytest $$tier --durations=15 $(PYTEST_ARGS); code=$$?; \
		[ $$code -eq 0 ] || [ $$code -eq 5 ] || status=$$code; \
	done; exit $$status

$(ROTORPY_STAMP):
	$(PYTHON) -m venv $(ROTORPY_VENV)
	$(ROTORPY_VENV)/bin/python -m pip --disable-pip-version-check --quiet install \
		rotorpy==$(ROTORPY_VERSION) "numba>=0.60,<0.69"
	touch $@

# Every script of benchmarks/ but the shared module and the comparison.
BENCHMARKS := $(filter-out benchmarks/common.py benchmarks/compare.py,$(wildcard benchmarks/*.py))

bench: setup $(ROTORPY_STAMP)
	rm -f benchmarks/results/*.json
	@failed=''; for script in $(BENCHMARKS); do echo "== $$script"; \
		ROTORPY_PYTHON=$(ROTORPY_VENV)/bin/python $(PY) $$script || failed="$$failed $$script"; \
	done; \
	$(PY) benchmarks/compare.py; compared=$$?; \
	if [ -n "$$failed" ]; then echo "make bench: could not measure:$$failed" >&2; exit 1; fi; \
	exit $$compared

bench-compare: setup
	$(PY) benchmarks/compare.py

lint: setup
	$(PY) -m flake8

clean:
	rm -rf $(VENV) $(ROTORPY_VENV) build out
