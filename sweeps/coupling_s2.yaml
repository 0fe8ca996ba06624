# The coupling study's second sampled catalog (issue 18), run as its own study because a study
# refuses a changed spec: catalog s2 (conf/terrains/sampled_s2.yaml, `sim catalog --seed 2
# --known 5 --unknown 6`; labels conf/labels/sampled_s2_eq1.yaml from nav fit + nav label) under
# permuted, rho 0, 0.5 and 1; and catalog s1 at rho 0.5, the one s1 condition
# sweeps/coupling_ext.yaml lacked (P2 needs it). Models, epochs and seeds as in coupling_ext.
#
# PREDICTIONS: P1-P5 of sweeps/coupling.yaml, written 2026-12-17 before any coupling cell ran,
# hold for catalog s2 unchanged (P5 does not apply: a sampled catalog has no `authored` looks).
# This spec was written after the paper-like and s1 cells had run (their outcome is in
# sweeps/results/coupling-trained/ and coupling-ext/) and before any s2 or s1/rho0.5 cell ran;
# nothing in it was chosen from a test figure.
# Catalog s2 was drawn by seed 2 in session 8 (before s1's results); its eq. (1) premise check
# (nav label --with-known): 3 of 5 known terrains are tracked best by their own controller
# (s2_k0 by s2_k1's, 2.8 vs 2.9 mm; s2_k3 by s2_k4's, 2.3 vs 3.1 mm); the unknown labels map
# 3 of 6 unknown terrains onto a known terrain of the same structure.
#
# Datasets (conf/sim/datasets/coupling.yaml; record them first):
#   for r in 0 0.5 1; do python -m vinet_lightning.sim dataset --profile coupling \
#       --catalog sampled_s2 --coupling material --rho $r --out out/coupling/s2_rho$r --workers 1; done
#   python -m vinet_lightning.sim dataset --profile coupling --catalog sampled_s2 \
#       --coupling permuted --out out/coupling/s2_permuted --workers 1
#   python -m vinet_lightning.sim dataset --profile coupling --catalog sampled_s1 \
#       --coupling material --rho 0.5 --out out/coupling/s1_rho0.5 --workers 1
#   make sweep SWEEP=coupling_s2
#   python bench/bench_coupling_gain.py --spec coupling_s2 --out sweeps/results/coupling-s2/gain.json
description: Coupling study - sampled catalog s2, and s1 at rho 0.5 (issue 18).
base:
  - conf/experiment/cls5.yaml
profile: cpu_smoke
# Epochs: the profile's 4 for every image-bearing model, 16 for IMU-only (as sweeps/coupling.yaml
# and coupling_ext.yaml: chosen there from validation curves only).
choices:
  condition:
    s1/rho0.5: {set: {data.init_args.sources: out/coupling/s1_rho0.5, data.init_args.terrains: sampled_s1, data.init_args.label_table: sampled_s1_eq1}}
    s2/permuted: {set: {data.init_args.sources: out/coupling/s2_permuted, data.init_args.terrains: sampled_s2, data.init_args.label_table: sampled_s2_eq1}}
    s2/rho0: {set: {data.init_args.sources: out/coupling/s2_rho0, data.init_args.terrains: sampled_s2, data.init_args.label_table: sampled_s2_eq1}}
    s2/rho0.5: {set: {data.init_args.sources: out/coupling/s2_rho0.5, data.init_args.terrains: sampled_s2, data.init_args.label_table: sampled_s2_eq1}}
    s2/rho1: {set: {data.init_args.sources: out/coupling/s2_rho1, data.init_args.terrains: sampled_s2, data.init_args.label_table: sampled_s2_eq1}}
  model:
    svm: {command: svm}
    imu: {config: [conf/model/imu_only.yaml], set: {trainer.max_epochs: 16}}
    image_pre: {config: [conf/model/image_only.yaml, conf/model/pretrained_lite0.yaml]}
    vinet: {}
    vinet_pre: {config: [conf/model/pretrained_lite0.yaml]}
grid:
  - {condition: [s1/rho0.5, s2/rho1, s2/rho0, s2/permuted, s2/rho0.5], model: [imu, image_pre, vinet_pre, vinet, svm]}
seeds: [0, 1, 2]
objective: {metric: val/acc, direction: maximize}
intermediate: val/acc
pruner: none
retries: 1
table:
  rows: [condition, model]
  metrics: [test/acc_unknown, val/acc]
  labels: {condition: Condition, model: Model, test/acc_unknown: Accuracy (unknown), val/acc: Val acc (known)}
  caption: Coupling study - sampled catalog s2, and s1 at rho 0.5 (issue 18)
