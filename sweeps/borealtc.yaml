# BorealTC (real Husky data, issue 14): the IMU branch with 6 channels (IMU), 8 (+ wheel
# velocities) and 10 (+ motor currents), with the spectral encoder (`spectral`, the experiment's
# default: Hamming spectra + CNN) and the paper's attention encoder (`imu`, eq. 2-3), and SVM-PCA,
# over the 5 folds of two protocols:
#   protocol: the published one: 5 s partitions (one log each, `data import borealtc
#             --partition-s 5`), stratified 5-fold CV over partitions, windows inside a partition
#   by_log:   whole runs held out (grouped, stratified 5-fold): the accuracy on a new run
# at two preprocessing settings: the protocol's (IMU 100 Hz, 1.7 s = D 170, stride 0.1 s) and the
# VINet default (30 Hz, D = 60). Normalisation statistics always come from the training folds.
# The hyper-parameters here are the experiment's, fixed: this grid does NOT choose them. The honest
# protocol (hyper-parameters chosen on inner folds of each training split only, 3 seeds per fold,
# mean ± std over seeds x folds) is `make borealtc` (sweeps/borealtc_nested_inner.yaml, then
# sweeps/borealtc_nested.yaml; its committed figures: sweeps/results/borealtc-nested/). Seeds
# vary the initialisation only: the folds stay fixed (data.init_args.seed: 0), so each row is
# 5 folds x 3 seeds of one split.
# Import first (make borealtc does it), then:
#   make sweep SWEEP=borealtc [WORKERS=2]
description: BorealTC - IMU branch (6/8/10 channels) and SVM-PCA, 5 folds, published protocol and whole runs held out.
base:
  - conf/experiment/borealtc.yaml
profile: null
choices:
  model:
    spectral: {}
    imu: {set: {model.net.imu_encoder: attention}}
    svm: {command: svm}
  channels:
    "6": {set: {model.net.imu_dims: 6, data.init_args.imu_channels: 6}}
    "8": {set: {model.net.imu_dims: 8, data.init_args.imu_channels: 8}}
    "10": {set: {model.net.imu_dims: 10, data.init_args.imu_channels: 10}}
  protocol:
    protocol: {set: {data.init_args.sources: out/borealtc/partitions}}
    by_log: {set: {data.init_args.sources: out/borealtc/runs}}
  setting:
    protocol: {set: {data.init_args.prep_config: conf/data/borealtc.yaml, model.net.window: 170}}
    vinet: {set: {data.init_args.prep_config: conf/data/borealtc_vinet.yaml, model.net.window: 60,
                  model.net.spectral_frame: 12, model.net.spectral_hop: 6}}
fixed:
  data.init_args.seed: 0                # the fold assignment, the same for every seed
  trainer.enable_model_summary: false
  trainer.num_sanity_val_steps: 0
  trainer.logger.init_args.log_model: false
grid:
  - {model: [spectral, imu, svm], channels: ["6", "8", "10"], protocol: [protocol, by_log],
     setting: [protocol, vinet], data.init_args.fold: [0, 1, 2, 3, 4]}
seeds: [0, 1, 2]
objective: {metric: val/acc, direction: maximize}
intermediate: val/acc
pruner: none
retries: 0
table:
  rows: [protocol, setting, model, channels]
  cols: [data.init_args.fold]
  metrics: [test/acc]
  labels: {protocol: Protocol, setting: Setting, model: Model, channels: IMU channels, data.init_args.fold: Fold, test/acc: Test accuracy}
  caption: BorealTC test accuracy per fold (published protocol and whole runs held out)
