# Paper setting "11 known surfaces" (Table cls11_comp): all terrains are classes, split 7:3.
#   python -m vinet_lightning fit --config conf/experiment/cls11.yaml --config conf/profile/cpu_smoke.yaml
trainer:
  default_root_dir: runs/cls11
  logger:
    class_path: vinet_lightning.lit.mlflow_logging.VINetMLFlowLogger
    init_args:
      experiment_name: cls11
data:
  class_path: vinet_lightning.data.VINetDataModule
  init_args:
    sources: out/sim_default
    terrains: paper             # conf/terrains/paper.yaml
    split: all_known            # the paper's cls11: known + unknown terrains are the 11 classes
    modality: both
    imu_channels: 8
    batch_size: 128
    num_workers: 2
