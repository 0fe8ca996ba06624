# vinet_lightning — the README's two commands are `make demo` and `make test`.
# Both set up the virtual environment themselves (idempotent: reinstalls only when pyproject.toml changes).

PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed-$(shell cat pyproject.toml | cksum | cut -d' ' -f1)
DEMO   ?= out/demo
export JSONARGPARSE_DEPRECATION_WARNINGS := off
export PYTHONWARNINGS := ignore::FutureWarning

.PHONY: help setup test test-slow lint format demo bench clean

help:  ## list the targets
	@grep -E '^[a-z-]+:.*## ' $(MAKEFILE_LIST) | awk -F':.*## ' '{printf "  make %-10s %s\n", $$1, $$2}'

$(STAMP): pyproject.toml
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	# torch first, pinned to the wheels on this machine's disk, so nothing pulls another torch
	$(PY) -m pip install -q torch==2.14.1 torchvision==0.29.1
	$(PY) -m pip install -q -e '.[dev]'
	@rm -f $(VENV)/.installed-*
	@touch $@

setup: $(STAMP)  ## create .venv and install the package with its stack (idempotent)

test: setup  ## the fast test suite (under ~15 min on 2 cores)
	$(PY) -m pytest -q -m "not slow and not postgres" -p no:cacheprovider

test-slow: setup  ## the slow tests (long simulations, full trainings, DDP)
	$(PY) -m pytest -q -m "slow" -p no:cacheprovider

lint: setup  ## ruff check + format check
	$(PY) -m ruff check src tests bench
	$(PY) -m ruff format --check src tests bench

format: setup  ## ruff format + autofix
	$(PY) -m ruff format src tests bench
	$(PY) -m ruff check --fix src tests bench

demo: setup  ## the main job end to end on simulated data (into $(DEMO)/)
	$(PY) -m vinet_lightning.sim dataset --profile demo --out $(DEMO)/logs --force
	$(PY) -m vinet_lightning.sim summary $(DEMO)/logs

bench: setup  ## run every benchmark under bench/ (figures printed and written to bench/results/)
	@for b in bench/bench_*.py; do echo "== $$b"; $(PY) $$b || exit 1; done

clean:  ## remove generated data (keeps .venv)
	rm -rf out cache runs bench/results
