# Evoscape: setup, tests, the demo, and the generation steps.
# Variables: RUN (run folder, default: this folder), PROFILE, POPULATION, SEED;
# for cluster-script: GEN (default: the latest generation), TASKS, CONCURRENT.

SHELL := /bin/bash
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
EVOSCAPE := $(BIN)/evoscape
STAMP := $(VENV)/.evoscape-installed
RUN ?= .
PROFILE ?= experiment1
POPULATION ?= 16
SEED ?= 1
DEMO_RUN ?= runs/demo
GEN ?=
TASKS ?=
CONCURRENT ?=

.PHONY: help setup povray test demo cluster-script clean

help:  ## List the targets
	@grep -E '^[a-z0-9-]+:.*## ' $(MAKEFILE_LIST) | awk -F':.*## ' '{printf "  make %-14s %s\n", $$1, $$2}'

setup: povray $(STAMP)  ## Install POV-Ray (if missing) and the Python environment

povray:
	@if command -v povray >/dev/null 2>&1; then :; \
	elif [ "$$(id -u)" = 0 ]; then \
	  echo "installing POV-Ray with apt-get"; \
	  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq povray >/dev/null; \
	elif command -v sudo >/dev/null 2>&1; then \
	  echo "installing POV-Ray with sudo apt-get"; \
	  sudo apt-get update -qq && sudo DEBIAN_FRONTEND=noninteractive apt-get install -y -qq povray >/dev/null; \
	else \
	  echo "error: POV-Ray is not installed and this user can neither apt-get nor sudo;" \
	       "install the Debian package 'povray' (POV-Ray 3.7) and run make again" >&2; exit 1; \
	fi

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install -q -e '.[test]'
	@touch $@

test: setup  ## Type-check and run the whole test suite
	$(BIN)/mypy --no-error-summary
	$(BIN)/python -m pytest -q

demo: setup  ## The main job: a small real run, in runs/demo
	$(EVOSCAPE) init --root $(DEMO_RUN) --profile $(PROFILE) --population $(POPULATION) --seed $(SEED) --force
	$(EVOSCAPE) show $(DEMO_RUN)/genomes/gen-0000/g0000-00.xml

cluster-script: setup  ## Write a Slurm job-array script rendering generation GEN of RUN
	$(EVOSCAPE) cluster slurm $(GEN) --root $(RUN) $(if $(TASKS),--tasks $(TASKS)) \
	  $(if $(CONCURRENT),--concurrent $(CONCURRENT))

clean:  ## Remove what runs produce (keeps the environment)
	rm -rf runs renders/gen-* renders/report genomes/gen-* genomes/run.toml .pytest_cache .mypy_cache
