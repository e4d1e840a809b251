# Terravolve: setup, tests, the demo, and the generation steps of a run.
#
#   make demo                      the main job: a small real evolution, with its report
#   make test                      lint, type-check and run the whole test suite
#   make check                     the fast loop: lint, types, contracts, tests needing no POV-Ray or browser
#   make init PROFILE=experiment2  start a run (in RUN, default this folder)
#   make render / score / next / auto / report     the generation steps
#
# Variables: RUN (run folder), PROFILE, POPULATION, SEED, JOBS, SIZE, QUALITY,
# BACKEND, MEASURE, GENERATIONS; for cluster-script GEN (default: the latest), TASKS,
# CONCURRENT. POV-Ray renders inside a bubblewrap sandbox; TERRAVOLVE_NO_SANDBOX=1 (in the
# environment or on make's command line) renders without it. `make help` lists the targets.

SHELL := /bin/bash
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
TERRAVOLVE := $(BIN)/terravolve
STAMP := $(VENV)/.terravolve-installed

RUN ?= .
PROFILE ?= landscape
POPULATION ?= 16
SEED ?= 1
JOBS ?=
# Empty: the run's own (genomes/run.toml; 320x240 draft for a run's first render).
SIZE ?=
QUALITY ?=
BACKEND ?= loky
MEASURE ?=
GENERATIONS ?= 10
TASKS ?=
CONCURRENT ?=

SIZE_FLAGS = $(if $(SIZE),--size $(SIZE)) $(if $(QUALITY),--quality $(QUALITY))
RENDER_FLAGS = $(SIZE_FLAGS) --backend $(BACKEND) $(if $(JOBS),--jobs $(JOBS))
# The latest generation of the run, as its four digits (empty before `make init`).
GEN = $(lastword $(patsubst $(RUN)/genomes/gen-%,%,$(sort $(wildcard $(RUN)/genomes/gen-[0-9][0-9][0-9][0-9]))))
GEN_DIR = $(RUN)/genomes/gen-$(GEN)
REN_DIR = $(RUN)/renders/gen-$(GEN)

.PHONY: help setup povray bubblewrap chromium ffmpeg slurm test check lint demo clean init render score next auto studio report \
        experiment1 experiment2 have-run cluster-script

help:  ## List the targets
	@grep -E '^[a-z0-9-]+:.*## ' $(MAKEFILE_LIST) | awk -F':.*## ' '{printf "  make %-13s %s\n", $$1, $$2}'

# ---- setup ---------------------------------------------------------------------------------

setup: povray bubblewrap $(STAMP)  ## Install POV-Ray and bubblewrap (if missing) and the Python environment

# apt_install NAME PROGRAM: install a Debian package when PROGRAM is not on PATH.
define apt_install
	@if command -v $(2) >/dev/null 2>&1; then :; \
	elif [ "$$(id -u)" = 0 ]; then \
	  echo "installing $(1) with apt-get"; \
	  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $(1) >/dev/null; \
	elif command -v sudo >/dev/null 2>&1; then \
	  echo "installing $(1) with sudo apt-get"; \
	  sudo apt-get update -qq && sudo DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $(1) >/dev/null; \
	else \
	  echo "error: $(2) is not installed and this user can neither apt-get nor sudo;" \
	       "install the Debian package '$(1)' and run make again" >&2; exit 1; \
	fi
endef

povray:
	$(call apt_install,povray,povray)

bubblewrap:  # the sandbox POV-Ray renders in (TERRAVOLVE_NO_SANDBOX=1 renders without it)
	$(call apt_install,bubblewrap,bwrap)

chromium:  # the gallery's and the studio's browser tests open their pages in headless Chromium
	$(call apt_install,chromium,chromium)

ffmpeg:  # ffprobe checks the fly-overs' colour tags (the video extra's ffmpeg has no ffprobe)
	$(call apt_install,ffmpeg,ffprobe)

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install -q -e '.[test]'
	@touch $@

# SLURM=1: also start a single-node Slurm (root only) so the sbatch test runs instead of skipping.
SLURM ?=

slurm:  # a single-node Slurm from Debian's packages, for tests/render/test_slurm.py
	@if [ "$$(id -u)" != 0 ]; then echo "SLURM=1 needs root; the Slurm test will be skipped" >&2; \
	elif ! bash tests/slurm_single_node.sh >/dev/null 2>&1; then \
	  echo "could not start a single-node Slurm; the Slurm test will be skipped" >&2; fi

# Lint (ruff), strict types (mypy, package and tests) and the layer contracts (import-linter).
lint: $(STAMP)
	$(BIN)/ruff check --quiet
	$(BIN)/mypy --no-error-summary
	$(BIN)/lint-imports --no-cache --no-logo

# The tests that need no POV-Ray, browser or cluster.
FAST_TESTS = not povray and not browser and not slow and not cluster and not slurm

# Two pytest workers (pytest-xdist): each test has its own folders (the reported run they
# share is made once, under a lock: tests/conftest.py), and a worker out of tests takes the
# other's (worksteal), so neither idles while the other has a queue.
CHECK_WORKERS ?= 2

# Python keeps its bytecode and pytest its rewritten test modules (in __pycache__) even where
# the environment says PYTHONDONTWRITEBYTECODE: else every worker and every command a test
# starts compiles them again, each run (about 4 CPU-s a worker for the tests alone).
PYTEST = PYTHONDONTWRITEBYTECODE= $(BIN)/python -m pytest

check: lint  ## The fast loop: lint, types, contracts, and the tests needing no POV-Ray or browser
	$(PYTEST) -q -n $(CHECK_WORKERS) --dist worksteal -m "$(FAST_TESTS)"

test: setup chromium ffmpeg $(if $(SLURM),slurm)  ## Lint, type-check and run the whole test suite (SLURM=1: with Slurm)
	@$(MAKE) -s --no-print-directory lint
	@# the Slurm daemons the slurm target started are stopped again, whatever the tests did
	status=0; $(PYTEST) -q --durations=15 || status=$$?; \
	$(if $(SLURM),[ "$$(id -u)" != 0 ] || bash tests/slurm_single_node.sh stop;) exit $$status

clean:  ## Remove what runs produce (keeps the environment)
	rm -rf runs renders/gen-* renders/report renders/autopilot.toml genomes/gen-* genomes/run.toml \
	       .pytest_cache .mypy_cache

# ---- a run, step by step (RUN=folder, default this one) ----------------------------------------

init: setup  ## Start a run: generation 0 of PROFILE (POPULATION genomes, SEED)
	$(TERRAVOLVE) init --root $(RUN) --profile $(PROFILE) --population $(POPULATION) --seed $(SEED)

have-run:
	@if [ -z "$(GEN)" ]; then echo "no generation in $(RUN)/genomes: run 'make init' first" >&2; exit 1; fi

render: setup have-run  ## Render the latest generation (only what is out of date)
	@$(MAKE) -s --no-print-directory $(REN_DIR)/renders.tsv

score: render  ## Score the latest generation's pictures (MEASURE, default gcf)
	@$(MAKE) -s --no-print-directory $(REN_DIR)/scores.tsv

.SECONDEXPANSION:
$(RUN)/renders/gen-%/renders.tsv: $$(wildcard $(RUN)/genomes/gen-$$*/*.xml)
	$(TERRAVOLVE) render $* --root $(RUN) $(RENDER_FLAGS)
	@touch $@

$(RUN)/renders/gen-%/scores.tsv: $(RUN)/renders/gen-%/renders.tsv
	$(TERRAVOLVE) score $* --root $(RUN) --measure $(or $(MEASURE),gcf)
	@touch $@

next: score  ## Breed from your ranking (or MEASURE's), render and score the new generation
	@echo $(TERRAVOLVE) next --root $(RUN) $(if $(MEASURE),--measure $(MEASURE)) $(RENDER_FLAGS)
	@$(TERRAVOLVE) next --root $(RUN) $(if $(MEASURE),--measure $(MEASURE)) $(RENDER_FLAGS) || { status=$$?; \
	  if [ $$status -eq 3 ] && [ -z "$(MEASURE)" ]; then echo "in make: make next MEASURE=gcf lets a measure rank it" >&2; fi; \
	  exit $$status; }

auto: setup have-run  ## The autopilot: MEASURE (default gcf) breeds GENERATIONS generations
	$(TERRAVOLVE) evolve --root $(RUN) --generations $(GENERATIONS) --measure $(or $(MEASURE),gcf) $(RENDER_FLAGS)

studio: setup have-run  ## Rank, compare and breed in the browser (PORT, default 8765)
	$(TERRAVOLVE) studio --root $(RUN) $(if $(PORT),--port $(PORT)) $(RENDER_FLAGS)

report: setup have-run  ## Fitness plot, contact sheets and gallery in renders/report/
	$(TERRAVOLVE) report --root $(RUN)

cluster-script: setup have-run  ## Write a Slurm job-array script rendering generation GEN of RUN
	$(TERRAVOLVE) cluster slurm $(GEN) --root $(RUN) $(SIZE_FLAGS) \
	  $(if $(TASKS),--tasks $(TASKS)) $(if $(CONCURRENT),--concurrent $(CONCURRENT))

# ---- the paper's experiments and the demo, each in a run folder of its own ----------------------

# experiment FOLDER,PROFILE,GENERATIONS,SIZE: start the run once, evolve it to GENERATIONS with the
# GCF autopilot (resuming an interrupted one; nothing to do when done), then write the report.
define experiment
	@test -f $(1)/genomes/run.toml || \
	  $(TERRAVOLVE) init --root $(1) --profile $(2) --population 16 --seed $(SEED)
	@if [ -f "$(1)/renders/gen-$$(printf %04d $(3))/scores.tsv" ]; then \
	  echo "$(1): generation $(3) is evolved already"; \
	else \
	  $(TERRAVOLVE) evolve --root $(1) --generations $(3) --measure gcf $(if $(4),--size $(4)) \
	    $(if $(QUALITY),--quality $(QUALITY)) \
	    --backend $(BACKEND) $(if $(JOBS),--jobs $(JOBS)); \
	fi
	@$(TERRAVOLVE) report --root $(1)
endef

experiment1: setup  ## The paper's Experiment 1 (Table 1, GCF autopilot) in runs/experiment1
	$(call experiment,runs/experiment1,experiment1,$(GENERATIONS),$(SIZE))

experiment2: setup  ## The paper's Experiment 2 (Table 2, GCF autopilot) in runs/experiment2
	$(call experiment,runs/experiment2,experiment2,$(GENERATIONS),$(SIZE))

demo: setup  ## The main job: the landscape profile, 3 autopilot generations at 160x120, in runs/demo
	$(call experiment,runs/demo,landscape,3,160x120)
	@echo
	@echo "Look at: runs/demo/renders/report/gen-0003.png (the last generation's contact sheet)"
	@echo "         runs/demo/renders/report/index.html (the gallery: open it in a browser)"
	@echo "Rank the pictures in runs/demo/renders/gen-0003/ (rename the best to 1-<id>.png, 2-…),"
	@echo "then: make next RUN=runs/demo (it renders at the run's 160x120)"
