# underact: Lagrangian -> equations -> gains -> C. `make help` lists the targets.
SHELL := /bin/bash
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
MODELS ?= ball_beam swing

.PHONY: help venv derive check-generated test lint demo clean

help:
	@echo "make demo    set up, derive every model, print where the outputs are"
	@echo "make test    set up, run pytest, ruff and mypy"
	@echo "make derive  regenerate generated/<model>/model.json and equations.md (MODELS='$(MODELS)')"
	@echo "make check-generated  regenerate into a temporary folder and diff against generated/"
	@echo "make venv    create .venv from pyproject.toml"

# The virtual environment is rebuilt whenever pyproject.toml changes.
$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

venv: $(STAMP)

derive: $(STAMP)
	$(PY) -m derive --out generated $(MODELS)

check-generated: $(STAMP)
	$(PY) -m derive --check generated $(MODELS)

lint: $(STAMP)
	$(PY) -m ruff check derive synth codegen tests
	$(PY) -m mypy

test: $(STAMP)
	$(PY) -m pytest
	$(MAKE) --no-print-directory lint

demo: derive
	@echo
	@for m in $(MODELS); do echo "  generated/$$m/model.json     exact symbolic results"; \
	  echo "  generated/$$m/equations.md   readable equations and the paper audit"; done

clean:
	rm -rf build
