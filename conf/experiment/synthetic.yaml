# Pipeline check on in-memory synthetic data (no dataset needed): tests, benches, first try.
#   python -m vinet_lightning fit --config conf/experiment/synthetic.yaml
trainer:
  default_root_dir: runs/synthetic
  max_epochs: 2
  accelerator: cpu
  logger:
    class_path: vinet_lightning.lit.mlflow_logging.VINetMLFlowLogger
    init_args:
      experiment_name: synthetic
model:
  net:
    backbone: test_efficientnet
    patch_size: 32
    shared_dim: 32
    head_hidden: 32
data:
  class_path: vinet_lightning.testing.synthetic_data.SyntheticDataModule
  init_args:
    num_classes: 5
    imu_channels: 8
    patch_size: 32
    batch_size: 16
