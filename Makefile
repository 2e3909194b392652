# underact: Lagrangian -> equations -> gains -> C. `make help` lists the targets.
# Each target runs the `underact` command line (underact/commands.py) on this folder, which is a project folder:
# `make derive` is `underact derive $(MODELS)`, and so on; a user of `pip install .` runs those commands directly.
SHELL := /bin/bash
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
UNDERACT := $(PY) -m underact --project $(CURDIR)
STAMP := $(VENV)/.installed
# Models are discovered: every models/<name>.py and every package models/<name>/ (the shipped examples).
ALL_MODELS := $(sort $(basename $(notdir $(wildcard models/[a-z]*.py))) \
	$(patsubst models/%/__init__.py,%,$(wildcard models/[a-z]*/__init__.py)))
# The folders installed as the one package `underact` (pyproject.toml's package-dir): underact.<folder>.
PACKAGE_DIRS := base derive synth codegen sim sweep firmware bench fmu models kinds
MODELS ?= $(ALL_MODELS)
MODEL ?=

.PHONY: help venv derive synth codegen build sim demo test lint check-generated clang clean \
	firmware firmware-tools firmware-tools-or-skip bench sweep pipeline models fmu

help:
	@echo "make demo             set up, then the pipeline (derive, synth, codegen, build, sim, plots) for every model"
	@echo "make test             set up, run pytest, ruff and mypy"
	@echo "make pipeline MODEL=m derive -> synth -> codegen -> build -> sim -> firmware for one model, seconds per stage"
	@echo "make derive           regenerate generated/<model>/model.json and equations.md (MODELS=... to choose)"
	@echo "make synth            regenerate generated/<model>/design.json and design.md"
	@echo "make codegen          regenerate generated/<model>/c/"
	@echo "make build            compile the generated C: gcc and clang, double and float, strict warnings"
	@echo "make sim              run the closed-loop scenarios, write CSV, figures and metrics to build/<model>/"
	@echo "make firmware         cross-compile the controllers for a Cortex-M4F, run them under QEMU, report"
	@echo "make fmu              FMI 2.0 FMUs (plant: ME + CS; closed loop: CS) from the generated C (build/<model>/fmu/)"
	@echo "make bench            time derive, generated C and the closed loop against SymPy, CasADi, SciPy (build/bench/)"
	@echo "make sweep            run every sweep the models declare on a Dask LocalCluster (build/<model>/sweep/)"
	@echo "                      SWEEP_ARGS='--runs 500 --scheduler tcp://host:8786 --workers 2' to change it"
	@echo "make check-generated  regenerate every stage into a temporary folder and diff against generated/"
	@echo "make models           list the models"
	@echo "make venv             create .venv from pyproject.toml"
	@echo "(each stage target runs \`underact <stage>\` on this folder: \`.venv/bin/underact --help\`)"

models: $(STAMP)
	@$(UNDERACT) models --names

# The virtual environment is rebuilt whenever pyproject.toml changes.
$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

venv: $(STAMP)

derive: $(STAMP)
	$(UNDERACT) derive $(MODELS)

synth: $(STAMP)
	$(UNDERACT) synth $(MODELS)

codegen: $(STAMP)
	$(UNDERACT) codegen $(MODELS)

# clang is a system tool: installed here when absent (Debian package), never assumed.
clang:
	@command -v clang >/dev/null || { apt-get update -q && apt-get install -y -q clang; }

build: $(STAMP) clang
	$(UNDERACT) build $(MODELS)

sim: build
	$(UNDERACT) sim $(MODELS)

# One model through every stage, with the seconds of each (firmware when the cross toolchain is installed).
pipeline: $(STAMP) clang
	@test -n "$(MODEL)" || { echo "usage: make pipeline MODEL=<name>   (models: $(ALL_MODELS))"; exit 2; }
	$(UNDERACT) pipeline $(MODEL)

demo: $(STAMP) clang
	$(UNDERACT) pipeline --no-firmware $(MODELS)
	@echo
	@echo "equations and paper audits: generated/<model>/equations.md   designs: generated/<model>/design.md"
	@echo "C sources: generated/<model>/c/   simulations, figures, metrics: build/<model>/"

# The Cortex-M4F cross toolchain, newlib and QEMU are system tools: installed here when absent (Debian packages).
FIRMWARE_PACKAGES := gcc-arm-none-eabi libnewlib-arm-none-eabi qemu-system-arm
FW_CPU := -mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard
FW_TOOLS_PRESENT := command -v arm-none-eabi-gcc >/dev/null && command -v qemu-system-arm >/dev/null \
  && [ -f "$$(arm-none-eabi-gcc $(FW_CPU) -print-file-name=librdimon.a)" ]
FW_INSTALL := apt-get update -q && DEBIAN_FRONTEND=noninteractive apt-get install -y -q $(FIRMWARE_PACKAGES)

firmware-tools:
	@$(FW_TOOLS_PRESENT) || { $(FW_INSTALL); }

# For `make test`: without root or network the firmware tests skip, and say why.
firmware-tools-or-skip:
	@$(FW_TOOLS_PRESENT) || { $(FW_INSTALL); } \
	  || echo "firmware toolchain not installable here: tests/test_firmware.py will skip"

firmware: $(STAMP) firmware-tools
	$(UNDERACT) firmware

bench: $(STAMP)
	$(UNDERACT) bench

# FMI 2.0 FMUs of every model's plant and closed loop, compiled from generated/<model>/c/ with gcc.
fmu: $(STAMP)
	$(UNDERACT) fmu $(MODELS)

# Robustness sweeps (derive.spec.Sweep) of the models that declare them; the others are skipped.
SWEEP_ARGS ?=
sweep: $(STAMP)
	$(UNDERACT) sweep $(SWEEP_ARGS) $(MODELS)

check-generated: $(STAMP)
	$(UNDERACT) derive --check generated $(MODELS)
	$(UNDERACT) synth --check generated $(MODELS)
	$(UNDERACT) codegen --check $(MODELS)

# mypy reads packages from folders, not from pyproject's package-dir: build/typecheck/underact is the installed
# layout as links to the sources (underact/* and underact/<folder> -> <folder>), which mypy checks as `underact`.
lint: $(STAMP)
	$(PY) -m ruff check underact $(PACKAGE_DIRS) tests
	rm -rf build/typecheck && mkdir -p build/typecheck/underact
	for f in underact/*.py; do ln -s ../../../$$f build/typecheck/underact/; done
	for d in $(PACKAGE_DIRS); do ln -s ../../../$$d build/typecheck/underact/$$d; done
	$(PY) -m mypy

# valgrind is a system tool too: installed here when absent; without root or network its tests skip, and say why.
valgrind:
	@command -v valgrind >/dev/null || { apt-get update -q && DEBIAN_FRONTEND=noninteractive apt-get install -y -q valgrind; } \
	  || echo "valgrind not installable here: the valgrind tests of tests/test_fuzz_c.py will skip"

test: $(STAMP) clang valgrind firmware-tools-or-skip
	$(PY) -m pytest
	$(MAKE) --no-print-directory lint

clean:
	rm -rf build
