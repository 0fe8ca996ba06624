# Paper setting "5 known surfaces and 6 unknown surfaces" (Table cls5_comp): train/val on the
# known terrains (classes p0..p4), test on the unknown terrains against their navigation labels
# (conf/labels/<label_table>.yaml). Compose with a profile:
#   python -m vinet_lightning fit  --config conf/experiment/cls5.yaml --config conf/profile/cpu_smoke.yaml
#   python -m vinet_lightning test --config conf/experiment/cls5.yaml --config conf/profile/cpu_smoke.yaml \
#       --ckpt_path runs/cls5/checkpoints/best.ckpt
# Baselines: add --config conf/model/imu_only.yaml (or image_only.yaml); SVM-PCA:
#   python -m vinet_lightning svm --config conf/experiment/cls5.yaml
trainer:
  default_root_dir: runs/cls5
  logger:
    class_path: vinet_lightning.lit.mlflow_logging.VINetMLFlowLogger
    init_args:
      experiment_name: cls5
data:
  class_path: vinet_lightning.data.VINetDataModule
  init_args:
    sources: out/sim_default    # folder of MCAP logs: the simulated paper-sized dataset (sim --profile default)
    terrains: paper             # conf/terrains/paper.yaml: the paper's 5 known + 6 unknown terrains
    split: known_unknown        # the paper's cls5: train/val on known, test on unknown terrains
    label_table: sim_eq1        # the simulator's own eq. (1) labels (nav label); `paper` (the
                                #   paper's Table) only for real logs of the paper's robot
    modality: both              # same samples for VINet and both branch baselines
    imu_channels: 8             # C: the network's IMU dims follow
    batch_size: 128
    num_workers: 2
