# The two commands of the workspace are `make demo` and `make test`; both install what is
# missing first (scripts/setup.sh: apt, .venv, pinned PyPI packages, catkin_make).
SHELL := /bin/bash
ENV := scripts/with-env.sh
PYTEST_ARGS ?=

.PHONY: all setup build demo test test-fast lint bench clean
all: demo

setup:
	@scripts/setup.sh

build: setup

demo: setup
	@$(ENV) python -m cgras.ros.mission

test: setup
	@$(ENV) python -m pytest $(PYTEST_ARGS)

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
