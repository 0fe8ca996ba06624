# Trainer defaults of every run (loaded as defaults by `python -m vinet_lightning`).
seed_everything: 42
trainer:
  accelerator: auto
  devices: 1
  deterministic: true         # same config + data -> same metrics (CPU)
  max_epochs: 200
  log_every_n_steps: 10
  enable_model_summary: true
  logger:
    class_path: vinet_lightning.lit.mlflow_logging.VINetMLFlowLogger
    init_args:
      experiment_name: vinet  # tracking URI: $MLFLOW_TRACKING_URI or sqlite:///registry/mlflow.db
  default_root_dir: runs/vinet # checkpoints/ and figures/ of the run go here (experiments set it)
  callbacks:
    - class_path: vinet_lightning.lit.callbacks.RunCheckpoint
      init_args:                # <default_root_dir>/checkpoints/{best,last}.ckpt
        filename: best
        monitor: val/acc
        mode: max
        save_last: true
        enable_version_counter: false
    # Ctrl-C (or a crash) leaves <default_root_dir>/checkpoints/interrupted.ckpt; resume with
    # `fit ... --ckpt_path <default_root_dir>/checkpoints/interrupted.ckpt`
    - class_path: vinet_lightning.lit.callbacks.InterruptCheckpoint
    - class_path: lightning.pytorch.callbacks.LearningRateMonitor
      init_args:
        logging_interval: epoch
    - class_path: vinet_lightning.lit.mlflow_logging.MLflowRunInfo
