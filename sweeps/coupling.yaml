# The coupling study (issue 18): does fusing image and IMU beat either alone on unknown terrains,
# and does that depend on whether look and mechanics share a cause?
#
# PREDICTIONS, written 2026-12-17 before any cell of this study ran (do not edit after):
#   P1  fusion gain G = acc(VINet) - max(acc(IMU), acc(image)) on the unknown terrains is about 0
#       (|G| < 0.05) under `permuted` and at rho 0, where the look carries no information about
#       the mechanics.
#   P2  G rises with rho: G(rho 1) > G(rho 0.5) > G(rho 0), for VINet pre-trained.
#   P3  pre-training helps (image pre-trained > image scratch, VINet pre-trained > VINet scratch)
#       only where rho > 0; at rho 0 and under `permuted` it makes no difference beyond noise.
#   P4  the IMU branch scores the same in every condition of one catalog (its physics do not
#       change with the look), within seed noise.
#   P5  `authored` sits between rho 0 and rho 1 (its looks relate to the mechanics only as far as
#       the hand-written values happen to: rank correlation of pairwise distances about 0.29).
#   If VINet pre-trained does not beat both branches at rho 1, that is a test of our
#   implementation: find out why before reading anything else into the table.
#
# Datasets (conf/sim/datasets/coupling.yaml; record them before the sweep; labels: the
# simulator's own eq. (1) tables, never conf/labels/paper.yaml):
#   for c in authored permuted; do python -m vinet_lightning.sim dataset --profile coupling \
#       --catalog paper --coupling $c --out out/coupling/paper_$c --workers 2; done
#   for r in 0 0.5 1; do python -m vinet_lightning.sim dataset --profile coupling \
#       --catalog paper_material --coupling material --rho $r --out out/coupling/paper_rho$r; done
#   sampled catalogs: python -m vinet_lightning.sim catalog --seed 1 --known 5 --unknown 6, then
#   nav fit --catalog sampled_s1 + nav label -> conf/labels/sampled_s1_eq1.yaml, and datasets
#   out/coupling/s1_{permuted,rho0,rho1} as above: they run in sweeps/coupling_ext.yaml.
#   make sweep SWEEP=coupling PROFILE=cpu_smoke
# Status 2026-12-17: all 75 cells ran (session 8): python bench/bench_coupling_gain.py
#   --out sweeps/results/coupling-trained/gain.json (the outcome beside these predictions);
#   the sweep's own table in sweeps/results/coupling/. Earlier (session 6) a frozen-feature
#   variant ran on paper_rho{0,0.5,1}: bench/bench_coupling_frozen.py -> sweeps/results/coupling-frozen/.
#   The sampled catalog s1 and a spectral-IMU check: sweeps/coupling_ext.yaml (its own study).
#   Session 9: the verdicts re-judged on 95 % intervals (bench/coupling_verdicts.py; nothing
#   retrained); catalog s1 diagnosed: bench/bench_s1_diagnosis.py -> bench/results/s1_diagnosis.json.
#   Session 10: catalog s2 (and s1 at rho 0.5) in sweeps/coupling_s2.yaml; why the fused head
#   follows the image in sweeps/coupling_fusion.yaml; VINet scratch at 16 epochs in
#   sweeps/coupling_scratch.yaml; every catalog pooled: python bench/bench_coupling_gain.py
#   --spec coupling coupling_ext coupling_s2 coupling_fusion coupling_scratch
#   --out sweeps/results/coupling-all/gain.json, F1-F3 by bench/bench_coupling_fusion.py.
description: Coupling study - fusion gain against the coupling of look and mechanics (issue 18).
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
  model:
    svm: {command: svm}
    imu: {config: [conf/model/imu_only.yaml], set: {trainer.max_epochs: 16}}
    image_pre: {config: [conf/model/image_only.yaml, conf/model/pretrained_lite0.yaml]}
    vinet: {}
    vinet_pre: {config: [conf/model/pretrained_lite0.yaml]}
grid:
  - {condition: [paper/rho1, paper/rho0, paper/permuted, paper/rho0.5, paper/authored], model: [imu, image_pre, vinet_pre, vinet, svm]}
seeds: [0, 1, 2]
objective: {metric: val/acc, direction: maximize}
intermediate: val/acc
pruner: none
retries: 1
table:
  rows: [condition, model]
  metrics: [test/acc_unknown, val/acc]
  labels: {condition: Condition, model: Model, test/acc_unknown: Accuracy (unknown), val/acc: Val acc (known)}
  caption: Coupling study (issue 18) - unknown-terrain accuracy per coupling condition and model
