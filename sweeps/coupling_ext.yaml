# Extension of the coupling study (sweeps/coupling.yaml; issue 18), run as its own study because
# a study refuses a changed spec: (1) the sampled catalog s1 (conf/terrains/sampled_s1.yaml,
# labels conf/labels/sampled_s1_eq1.yaml from nav fit + nav label) under permuted, rho 0 and
# rho 1; (2) a check of the IMU branch on the paper-like catalog: the spectral IMU encoder.
#
# PREDICTIONS: P1-P5 of sweeps/coupling.yaml, written 2026-12-17 before either study ran, hold
# for catalog s1 unchanged (P5 does not apply: s1 has no `authored` looks).
# Why (2) was added (2026-12-17, after coupling's paper/rho1 cells ran, before this spec ran):
# VINet pre-trained did not beat the image branch at rho 1, and the IMU network's known-terrain
# val/acc was 0.42 against SVM-PCA's 0.78 on the same windows. The spectral encoder (Hamming
# spectra of 0.4 s frames every 0.2 s; at 30 Hz 12 / 6 samples) is the one that reaches
# 94.6 % on BorealTC; imu_spectral and vinet_pre_spectral are diagnostics, not part of P1-P5.
#
# Datasets (record them first; conf/sim/datasets/coupling.yaml):
#   for r in 0 1; do python -m vinet_lightning.sim dataset --profile coupling --catalog sampled_s1 \
#       --coupling material --rho $r --out out/coupling/s1_rho$r; done
#   python -m vinet_lightning.sim dataset --profile coupling --catalog sampled_s1 --coupling permuted \
#       --out out/coupling/s1_permuted
#   and out/coupling/paper_rho{0,1} as in sweeps/coupling.yaml.
#   make sweep SWEEP=coupling_ext
description: Coupling study extension - catalog s1 and the spectral IMU check (issue 18).
base:
  - conf/experiment/cls5.yaml
profile: cpu_smoke
# Epochs: the profile's 4 for every image-bearing model (val/acc 1.000 after 4 epochs on
# paper_rho1, seed 0, image pre-trained); 16 for IMU-only, whose val/acc on the same data
# (seed 1) climbs until about epoch 7 and then stays at 0.46-0.49 up to epoch 40 (train/acc 0.97):
# at 4 epochs its seeds scattered 0.20-0.45. Chosen from validation curves only; no test figure
# entered the choice.
choices:
  condition:
    paper/authored: {set: {data.init_args.sources: out/coupling/paper_authored, data.init_args.terrains: paper, data.init_args.label_table: sim_eq1}}
    paper/permuted: {set: {data.init_args.sources: out/coupling/paper_permuted, data.init_args.terrains: paper, data.init_args.label_table: sim_eq1}}
    paper/rho0: {set: {data.init_args.sources: out/coupling/paper_rho0, data.init_args.terrains: paper_material, data.init_args.label_table: sim_eq1_material}}
    paper/rho0.5: {set: {data.init_args.sources: out/coupling/paper_rho0.5, data.init_args.terrains: paper_material, data.init_args.label_table: sim_eq1_material}}
    paper/rho1: {set: {data.init_args.sources: out/coupling/paper_rho1, data.init_args.terrains: paper_material, data.init_args.label_table: sim_eq1_material}}
    s1/permuted: {set: {data.init_args.sources: out/coupling/s1_permuted, data.init_args.terrains: sampled_s1, data.init_args.label_table: sampled_s1_eq1}}
    s1/rho0: {set: {data.init_args.sources: out/coupling/s1_rho0, data.init_args.terrains: sampled_s1, data.init_args.label_table: sampled_s1_eq1}}
    s1/rho1: {set: {data.init_args.sources: out/coupling/s1_rho1, data.init_args.terrains: sampled_s1, data.init_args.label_table: sampled_s1_eq1}}
  model:
    svm: {command: svm}
    imu: {config: [conf/model/imu_only.yaml], set: {trainer.max_epochs: 16}}
    image_pre: {config: [conf/model/image_only.yaml, conf/model/pretrained_lite0.yaml]}
    vinet: {}
    vinet_pre: {config: [conf/model/pretrained_lite0.yaml]}
    # added 2026-12-17 after paper/rho1 ran (VINet pre-trained did not beat the image branch and
    # the IMU network's known-terrain val/acc was 0.42 against SVM-PCA's 0.78 on the same
    # windows): the spectral IMU encoder of the BorealTC runs (at 30 Hz: 0.4 s frames every
    # 0.2 s), alone and inside VINet pre-trained -- a check of the IMU branch, not part of P1-P5
    imu_spectral: {config: [conf/model/imu_only.yaml], set: {trainer.max_epochs: 16, model.net.imu_encoder: spectral, model.net.spectral_frame: 12, model.net.spectral_hop: 6}}
    vinet_pre_spectral: {config: [conf/model/pretrained_lite0.yaml], set: {model.net.imu_encoder: spectral, model.net.spectral_frame: 12, model.net.spectral_hop: 6}}
grid:
  - {condition: [paper/rho1, paper/rho0], model: [imu_spectral, vinet_pre_spectral]}
  - {condition: [s1/rho1, s1/rho0, s1/permuted], model: [imu, image_pre, vinet_pre, vinet, svm]}
seeds: [0, 1, 2]
objective: {metric: val/acc, direction: maximize}
intermediate: val/acc
pruner: none
retries: 1
table:
  rows: [condition, model]
  metrics: [test/acc_unknown, val/acc]
  labels: {condition: Condition, model: Model, test/acc_unknown: Accuracy (unknown), val/acc: Val acc (known)}
  caption: Coupling study extension (issue 18) - catalog s1 and the spectral IMU check
