# The two commands of the README: `make run` and `make test`. Both create the
# environment when it is missing, build the workspace, then run or test.
SHELL := /bin/bash
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
ENVSH := source scripts/env.sh

.PHONY: all env build run test bench clean

all: build

$(STAMP): requirements.txt
	test -x $(PY) || python3 -m venv $(VENV)
	$(PY) -m pip install --quiet --disable-pip-version-check -r requirements.txt
	touch $(STAMP)

env: $(STAMP)

build: $(STAMP)
	mkdir -p build
	$(ENVSH) && env -u AMENT_PREFIX_PATH colcon --log-base build/colcon-log build --symlink-install \
	    --event-handlers console_cohesion- --base-paths src > build/colcon.out 2>&1 || { cat build/colcon.out; exit 1; }
	@echo "built: $$(ls install | grep -c auv_) packages in install/"

run: build
	$(ENVSH) && python -m auv_bringup.paper_run

test: build
	$(ENVSH) && python -m pytest -q tests

bench: build
	$(ENVSH) && python -m auv_bringup.bench && python -m auv_batch.bench_batch

clean:
	rm -rf build install log runs/latest
