# Real robot data: BorealTC (Husky A200, five terrains, no camera) through the IMU branch.
# First import the dataset (make borealtc does all of this):
#   python -m vinet_lightning.data import borealtc ../shared/data/borealtc out/borealtc/runs
#   python -m vinet_lightning.data import borealtc ../shared/data/borealtc out/borealtc/partitions --partition-s 5
# This file: the published protocol (5 s partitions, stratified 5-fold CV over partitions, 1.7 s
# windows every 0.1 s, IMU 100 Hz, wheel data held), fold 0, IMU + wheel velocities + currents:
#   python -m vinet_lightning fit --config conf/experiment/borealtc.yaml
# The hyper-parameters below are one fixed candidate (f32e12); `make borealtc` chooses between
# candidates (conf/experiment/borealtc_f16e8.yaml, borealtc_f32e12.yaml) per outer fold on inner
# folds of its training logs only (sweeps/borealtc_nested_inner.yaml, then the refit
# sweeps/borealtc_nested.yaml); one inner fold by hand:
#   --data.init_args.inner_folds 2 --data.init_args.inner_fold 0..1
# The IMU branch uses the spectral encoder (Hamming spectra of 0.4 s frames every 0.2 s, 32-map
# CNN; models/imu_spectral.py), 12 epochs; the paper's attention encoder (eq. 2-3) is
#   --model.net.imu_encoder attention
# Variants (what sweeps/borealtc.yaml runs):
#   channels: --data.init_args.imu_channels 6|8|10 (the network's C and D follow the data)
#   fold:     --data.init_args.fold 0..4
#   leak-free (whole runs held out): --data.init_args.sources out/borealtc/runs
#   VINet default (30 Hz, D = 60): --data.init_args.prep_config conf/data/borealtc_vinet.yaml
#       --model.net.spectral_frame 12 --model.net.spectral_hop 6
#   SVM-PCA on the same folds: python -m vinet_lightning svm --config conf/experiment/borealtc.yaml
trainer:
  default_root_dir: runs/borealtc
  max_epochs: 12
  accelerator: cpu
  devices: 1
  logger:
    class_path: vinet_lightning.lit.mlflow_logging.VINetMLFlowLogger
    init_args:
      experiment_name: borealtc
model:
  net:
    modality: imu
    imu_encoder: spectral    # Hamming spectra + CNN; frames in samples at 100 Hz (0.4 s / 0.2 s)
    spectral_frame: 40
    spectral_hop: 20
    spectral_filters: 32
  lr: 0.001
  lr_decay: 0.85
data:
  class_path: vinet_lightning.data.VINetDataModule
  init_args:
    sources: out/borealtc/partitions   # one log per 5 s partition: by_log = CV over partitions
    terrains: borealtc                 # conf/terrains/borealtc.yaml: all five terrains known
    split: by_log                      # grouped by log, stratified by terrain
    folds: 5
    fold: 0
    val_fraction: 0.1                  # logs of the training folds kept for model selection
    topics: borealtc                   # conf/data/topics/borealtc.yaml
    prep_config: conf/data/borealtc.yaml
    modality: imu                      # no camera
    imu_channels: 10                   # 6 IMU + velL, velR + curL, curR (the network's C follows)
    batch_size: 128
    num_workers: 0
