# The two commands of the workspace are `make demo` (CGRAS) and `make test`; both install what is
# missing first (scripts/setup.sh: apt, .venv, pinned PyPI packages, catkin_make).
# `make demo-pickplace` runs the second application (conveyor pick-and-place); options through
# PICKPLACE_ARGS, e.g. make demo-pickplace PICKPLACE_ARGS="--objects 10 --belt-speed 0.2 --arm panda".
# `make demo-multi` runs two UR10s sharing one CGRAS tank in one sim world (launch/cell_multi.launch);
# options through MULTI_ARGS, e.g. make demo-multi MULTI_ARGS="--real-time-factor 2 --sequential".
# `make demo-mixed` runs the mixed cell: one UR10 doing CGRAS on its tank while another picks from
# the conveyor, in one sim world (launch/cell_mixed.launch); options through MIXED_ARGS, e.g.
# make demo-mixed MIXED_ARGS="--objects 6 --sequential".
# Every mission writes its run report (runs/<ts>/report.html); `make report` (re)builds it from a run
# folder or bag: make report RUN=runs/20261218-120000 REPORT_ARGS="--plugin module:attr" (default: the newest run).
SHELL := /bin/bash
ENV := scripts/with-env.sh
PYTEST_ARGS ?=
PICKPLACE_ARGS ?=
MULTI_ARGS ?=
MIXED_ARGS ?=
RUN ?= $(lastword $(sort $(wildcard runs/2*)))
REPORT_ARGS ?=

.PHONY: all setup build demo demo-pickplace demo-multi demo-mixed report test test-fast lint bench clean
all: demo

setup:
	@scripts/setup.sh

build: setup

demo: setup
	@$(ENV) python -m cgras.ros.mission

demo-pickplace: setup
	@$(ENV) python -m pickplace.ros.mission $(PICKPLACE_ARGS)

demo-multi: setup
	@$(ENV) python -m cgras.ros.mission_multi $(MULTI_ARGS)

demo-mixed: setup
	@$(ENV) python -m mixed_cell.ros.mission $(MIXED_ARGS)

report: setup
	@test -n "$(RUN)" || { echo "make report: no run folder (give RUN=runs/<timestamp> or a bag)"; exit 2; }
	@$(ENV) python -m task_trees.report $(RUN) $(REPORT_ARGS)

# Two workers: every ROS-master test in one group, in order on one worker; the other tests by
# file on the other (conftest.py).
test: setup
	@$(ENV) python -m pytest -n 2 --dist loadgroup --durations=15 $(PYTEST_ARGS)

# The tests that need no ROS master (no rostest files): the developer's inner loop, on two
# workers; a file's tests stay together and in order (some share a module-scoped rig).
test-fast: setup
	@$(ENV) python -m pytest -m "not ros" -n 2 --dist loadfile $(PYTEST_ARGS)

# ruff (style, bugs, import order, complexity) on everything; mypy on the ROS-free packages.
lint: setup
	@$(ENV) ruff check .
	@$(ENV) mypy

bench: setup
	@$(ENV) python bench/run_all.py

clean:
	rm -rf build devel runs/* bench/results/*.json .pytest_cache build.log
