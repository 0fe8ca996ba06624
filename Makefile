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

.PHONY: help setup test test-slow lint format demo train nav borealtc mlflow-ui sweep sweep-worker dashboard bench clean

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
	$(PY) -m pytest -q -m "not slow" -p no:cacheprovider --durations=25

test-slow: setup  ## the slow tests (long simulations, full trainings, DDP)
	$(PY) -m pytest -q -m "slow" -p no:cacheprovider

lint: setup  ## ruff check + format check + the import contracts of pyproject.toml (import-linter)
	$(PY) -m ruff check src tests bench
	$(PY) -m ruff format --check src tests bench
	$(VENV)/bin/lint-imports

format: setup  ## ruff format + autofix
	$(PY) -m ruff format src tests bench
	$(PY) -m ruff check --fix src tests bench

SIM_DATA ?= out/sim_default
DEMO_SPLIT := --data.init_args.sources $(DEMO)/logs --data.init_args.terrains paper_material --data.init_args.label_table $(DEMO)/sim_eq1.yaml --data.init_args.block_s 5 --data.init_args.guard_s 2
CLS5 := --config conf/experiment/cls5.yaml --config conf/profile/cpu_smoke.yaml
# the demo: the material world (look and mechanics from one material) with pre-trained Lite0;
# 1 epoch: known-terrain val/acc 0.96 after epoch 1 and 0.98 after epoch 2 (validation data of
# out/demo_q, 2026-12-17); one epoch keeps the demo under 10 minutes
DEMO_CLS5 := --config conf/experiment/cls5.yaml --config conf/profile/pretrained.yaml --trainer.max_epochs 1
DEMO_LOG := $(DEMO)/logs/perception/m_transition_s0022.mcap
# the demo's training and test use both cores (the demo runs alone; the one-thread default above
# is for shared cores)
DEMO_THREADS ?= 2

demo: setup  ## the main job end to end on simulated data (into $(DEMO)/, about 10 min)
	@echo "== 1/10 simulate: a small material-world dataset (look and mechanics from one material, rho 1, per-log appearance) -> $(DEMO)/logs"
	$(PY) -m vinet_lightning.sim dataset --profile demo --out $(DEMO)/logs --force --workers 2
	$(PY) -m vinet_lightning.sim summary $(DEMO)/logs
	@echo "== 2/10 prepare: logs -> cached (patch, IMU+PWM window, label) samples"
	$(PY) -m vinet_lightning.data prepare $(DEMO)/logs --block-s 5 --guard-s 2 --terrains paper_material
	$(PY) -m vinet_lightning.data inspect $(DEMO_LOG) --sheet $(DEMO)/contact_sheet.png
	@echo "== 3/10 controllers: a GP + NMPC per known terrain from the excitation logs"
	$(PY) -m vinet_lightning.nav fit --logs $(DEMO)/logs --catalog paper_material --out $(DEMO)/controllers --force
	@echo "== 4/10 navigation labels for the unknown terrains by tracking RMSE (eq. 1)"
	$(PY) -m vinet_lightning.nav label --controllers $(DEMO)/controllers --references circle lane_change figure_eight --out $(DEMO)/sim_eq1.yaml --force
	@echo "== 5/10 train VINet (cls5, pretrained profile: EfficientNet-Lite0 ImageNet weights), logged to MLflow (registry/mlflow.db)"
	OMP_NUM_THREADS=$(DEMO_THREADS) $(PY) -m vinet_lightning fit $(DEMO_CLS5) $(DEMO_SPLIT) --trainer.default_root_dir $(DEMO)/runs/cls5
	@echo "== 6/10 test on the unknown terrains against their navigation labels (test/acc beside test/majority_baseline)"
	OMP_NUM_THREADS=$(DEMO_THREADS) $(PY) -m vinet_lightning test $(DEMO_CLS5) $(DEMO_SPLIT) --trainer.default_root_dir $(DEMO)/runs/cls5 --ckpt_path $(DEMO)/runs/cls5/checkpoints/best.ckpt
	@echo "== 7/10 register the model with its controllers and promote it to champion (conf/registry/demo_policy.yaml), else to candidate"
	$(PY) -m vinet_lightning.registry register --ckpt $(DEMO)/runs/cls5/checkpoints/best.ckpt --controllers $(DEMO)/controllers
	$(PY) -m vinet_lightning.registry promote vinet latest --alias champion --else-alias candidate --policy conf/registry/demo_policy.yaml --ref-out $(DEMO)/model_ref
	$(PY) -m vinet_lightning.registry show $$(cat $(DEMO)/model_ref)
	@echo "== 8/10 deploy: the robot bundle of $$(cat $(DEMO)/model_ref) (TorchScript + controllers + compiled NMPC; --formats adds onnx, pt2) -> $(DEMO)/dist, verified"
	$(PY) -m vinet_lightning.deploy --model $$(cat $(DEMO)/model_ref) --out $(DEMO)/dist --force
	$(PY) -m vinet_lightning.deploy verify $$(ls -td $(DEMO)/dist/vinet-v*/ | head -1)
	@echo "== 9/10 navigate mulch -> soil -> artificial grass: the on-robot runtime from the verified bundle (and the oracle) vs single-terrain controllers"
	$(PY) -m vinet_lightning.nav navigate --course m_mulch_soil_artificial_grass --controllers $(DEMO)/controllers --labels $(DEMO)/sim_eq1.yaml --references slalom lane_change --seeds 0 --bundle $$(ls -td $(DEMO)/dist/vinet-v*/ | head -1) --out-dir $(DEMO)/nav --force
	@echo "== 10/10 on-robot runtime: replay a recorded log through the bundle's loop (decisions, faults, latency per stage)"
	$(PY) -m vinet_lightning.runtime --bundle $$(ls -td $(DEMO)/dist/vinet-v*/ | head -1) --replay $(DEMO_LOG) --out $(DEMO)/runtime/replay.mcap
	@echo "demo done: $(DEMO)/ (contact_sheet.png, nav/*.png, dist/, runtime/*.mcap); runs: make mlflow-ui"

train: setup  ## cls5 VINet on the simulated default dataset (cpu_smoke profile): fit + test, in MLflow
	@test -f $(SIM_DATA)/dataset.json || $(PY) -m vinet_lightning.sim dataset --profile default --out $(SIM_DATA) --workers 2
	$(PY) -m vinet_lightning.data prepare $(SIM_DATA)
	$(PY) -m vinet_lightning fit $(CLS5) --data.init_args.sources $(SIM_DATA)
	$(PY) -m vinet_lightning test $(CLS5) --data.init_args.sources $(SIM_DATA) --ckpt_path runs/cls5/checkpoints/best.ckpt

nav: setup  ## full-size controllers, eq. (1) label table (conf/labels/sim_eq1.yaml) and the course table
	$(PY) -m vinet_lightning.nav fit --out out/controllers --force
	$(PY) -m vinet_lightning.nav label --controllers out/controllers --force
	$(PY) -m vinet_lightning.nav navigate --controllers out/controllers --baselines all --force

BOREALTC ?= ../shared/data/borealtc
BTC_OUT ?= sweeps/results/borealtc_nested
borealtc: setup  ## real Husky data: import BorealTC; the nested protocol through LightningCLI sweeps: sweeps/borealtc_nested_inner.yaml scores the candidates on inner folds of each training split, sweeps/borealtc_nested.yaml refits each outer fold's choice with 3 seeds (5 folds x 2 protocols), + SVM-PCA (sweeps/borealtc_svm.yaml); report in $(BTC_OUT)/ (many hours on 2 cores; resumable) [BTC_OUT=dir STORAGE=url WORKERS=n]
	$(PY) -m vinet_lightning.data import borealtc $(BOREALTC) out/borealtc/runs
	$(PY) -m vinet_lightning.data import borealtc $(BOREALTC) out/borealtc/partitions --partition-s 5
	nice $(PY) -m vinet_lightning.sweep run borealtc_nested_inner --storage $(STORAGE) --workers $(WORKERS)
	nice $(PY) -m vinet_lightning.sweep run borealtc_nested --storage $(STORAGE) --workers $(WORKERS)
	nice $(PY) -m vinet_lightning.sweep run borealtc_svm --storage $(STORAGE) --workers $(WORKERS)
	$(PY) -m vinet_lightning.sweep.analysis borealtc --export --storage $(STORAGE) --out $(BTC_OUT)

MLFLOW_PORT ?= 5000
mlflow-ui: setup  ## browse registered models and runs on http://127.0.0.1:5000/#/models [MLFLOW_PORT=5000]
	@echo "MLflow UI: http://127.0.0.1:$(MLFLOW_PORT)/#/models  (registered models; runs: Experiments."
	@echo "  If it opens in the GenAI view, switch to 'Model training' at the top left.)"
	$(VENV)/bin/mlflow ui --backend-store-uri sqlite:///registry/mlflow.db --default-artifact-root $(CURDIR)/registry/artifacts --host 127.0.0.1 --port $(MLFLOW_PORT)

SWEEP   ?= smoke
WORKERS ?= 1
STORAGE ?= sqlite:///registry/optuna.db
SWEEP_ARGS = $(SWEEP) --storage $(STORAGE) $(if $(PROFILE),--profile $(PROFILE)) $(if $(STUDY),--study $(STUDY))

sweep: setup  ## Optuna study sweeps/$(SWEEP).yaml [PROFILE=cpu_smoke] [WORKERS=2] [STORAGE=url]; table in sweeps/results/
	$(PY) -m vinet_lightning.sweep run $(SWEEP_ARGS) --workers $(WORKERS)

sweep-worker: setup  ## join a shared study from this machine: make sweep-worker SWEEP=... STORAGE=postgresql://...
	$(PY) -m vinet_lightning.sweep run $(SWEEP_ARGS) --workers $(WORKERS) --no-table

dashboard: setup  ## optuna-dashboard on the study storage: http://127.0.0.1:8080
	$(VENV)/bin/optuna-dashboard --host 127.0.0.1 --port 8080 $(STORAGE)

bench: setup  ## run every benchmark under bench/ (figures printed and written to bench/results/)
	@for b in bench/bench_*.py; do echo "== $$b"; $(PY) $$b || exit 1; done

clean:  ## remove generated data (keeps .venv)
	rm -rf out cache runs bench/results
