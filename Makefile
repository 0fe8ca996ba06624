# vinet_lightning — the README's two commands are `make demo` and `make test`.
# Both set up the virtual environment themselves (idempotent: reinstalls only when pyproject.toml changes).

PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed-$(shell cat pyproject.toml | cksum | cut -d' ' -f1)
DEMO   ?= out/demo
export JSONARGPARSE_DEPRECATION_WARNINGS := off
export PYTHONWARNINGS := ignore::FutureWarning
# one torch thread per process: on 2 shared cores, 2 intra-op threads made training steps 5-10x slower
export OMP_NUM_THREADS ?= 1

.PHONY: help setup test test-slow lint format demo train nav mlflow-ui bench clean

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

SIM_DATA ?= out/sim_default
DEMO_SPLIT := --data.init_args.sources $(DEMO)/logs --data.init_args.label_table $(DEMO)/sim_eq1.yaml --data.init_args.block_s 5 --data.init_args.guard_s 2
CLS5 := --config conf/experiment/cls5.yaml --config conf/profile/cpu_smoke.yaml

demo: setup  ## the main job end to end on simulated data (into $(DEMO)/, about 10 min)
	@echo "== 1/7 simulate: a small dataset of all 12 terrains -> $(DEMO)/logs"
	$(PY) -m vinet_lightning.sim dataset --profile demo --out $(DEMO)/logs --force --workers 2
	$(PY) -m vinet_lightning.sim summary $(DEMO)/logs
	@echo "== 2/7 prepare: logs -> cached (patch, IMU+PWM window, label) samples"
	$(PY) -m vinet_lightning.data prepare $(DEMO)/logs --block-s 5 --guard-s 2
	$(PY) -m vinet_lightning.data inspect $(DEMO)/logs/perception/transition_s0011.mcap --sheet $(DEMO)/contact_sheet.png
	@echo "== 3/7 controllers: a GP + NMPC per known terrain from the excitation logs"
	$(PY) -m vinet_lightning.nav fit --logs $(DEMO)/logs --out $(DEMO)/controllers --force
	@echo "== 4/7 navigation labels for the unknown terrains by tracking RMSE (eq. 1)"
	$(PY) -m vinet_lightning.nav label --controllers $(DEMO)/controllers --references circle lane_change figure_eight --out $(DEMO)/sim_eq1.yaml --force
	@echo "== 5/7 train VINet (cls5, cpu_smoke profile), logged to MLflow (registry/mlflow.db)"
	$(PY) -m vinet_lightning fit $(CLS5) $(DEMO_SPLIT) --trainer.default_root_dir $(DEMO)/runs/cls5
	@echo "== 6/7 test on the unknown terrains against their navigation labels"
	$(PY) -m vinet_lightning test $(CLS5) $(DEMO_SPLIT) --trainer.default_root_dir $(DEMO)/runs/cls5 --ckpt_path $(DEMO)/runs/cls5/checkpoints/best.ckpt
	@echo "== 7/7 navigate mulch -> soil -> artificial grass: adaptive (oracle, VINet) vs single-terrain controllers"
	$(PY) -m vinet_lightning.nav navigate --controllers $(DEMO)/controllers --labels $(DEMO)/sim_eq1.yaml --references slalom lane_change --seeds 0 1 --ckpt $(DEMO)/runs/cls5/checkpoints/best.ckpt --out-dir $(DEMO)/nav --force
	@echo "demo done: $(DEMO)/ (contact_sheet.png, nav/*.png); runs: make mlflow-ui"

train: setup  ## cls5 VINet on the simulated default dataset (cpu_smoke profile): fit + test, in MLflow
	@test -f $(SIM_DATA)/dataset.json || $(PY) -m vinet_lightning.sim dataset --profile default --out $(SIM_DATA) --workers 2
	$(PY) -m vinet_lightning.data prepare $(SIM_DATA)
	$(PY) -m vinet_lightning fit $(CLS5) --data.init_args.sources $(SIM_DATA)
	$(PY) -m vinet_lightning test $(CLS5) --data.init_args.sources $(SIM_DATA) --ckpt_path runs/cls5/checkpoints/best.ckpt

nav: setup  ## full-size controllers, eq. (1) label table (conf/labels/sim_eq1.yaml) and the course table
	$(PY) -m vinet_lightning.nav fit --out out/controllers --force
	$(PY) -m vinet_lightning.nav label --controllers out/controllers --force
	$(PY) -m vinet_lightning.nav navigate --controllers out/controllers --baselines all --force

mlflow-ui: setup  ## browse runs and models: http://127.0.0.1:5000
	$(VENV)/bin/mlflow ui --backend-store-uri sqlite:///registry/mlflow.db --default-artifact-root registry/artifacts

bench: setup  ## run every benchmark under bench/ (figures printed and written to bench/results/)
	@for b in bench/bench_*.py; do echo "== $$b"; $(PY) $$b || exit 1; done

clean:  ## remove generated data (keeps .venv)
	rm -rf out cache runs bench/results
