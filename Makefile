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

# The tests that need no ROS master (no rostest files): the developer's inner loop.
test-fast: setup
	@$(ENV) python -m pytest -m "not ros" $(PYTEST_ARGS)

# ruff (style, bugs, import order, complexity) on everything; mypy on the ROS-free packages.
lint: setup
	@$(ENV) ruff check .
	@$(ENV) mypy

bench: setup
	@$(ENV) python bench/run_all.py

clean:
	rm -rf build devel runs/* bench/results/*.json .pytest_cache build.log
