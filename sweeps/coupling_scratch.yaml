# A convergence check of the coupling studies (issue 18: "show the learning curves converge"),
# run as its own study. Written 2026-12-17 after coupling, coupling_ext, coupling_s2 and
# coupling_fusion had run, before any cell of this spec ran.
#
# VINet scratch ran 4 epochs (the cpu_smoke profile) in every coupling study, and its val/acc was
# still rising at epoch 3 (sweeps/results/coupling*/learning_curves.png), so P3 (pre-training
# helps only where rho > 0; vinet_pre - vinet per seed) compares a converged model with an
# unconverged one. This spec trains VINet scratch for 16 epochs (as the IMU-only cells) on the
# paper-like catalog and s2 at rho 0 and 1, same datasets and seeds (so the same splits).
# EXPECTATION (a check, not one of P1-P5): its val/acc plateaus within 16 epochs; whether its
# unknown-terrain accuracy moves is what the check is for. The epoch count comes from the IMU
# cells' validation curves; no test figure entered it.
#   make sweep SWEEP=coupling_scratch
#   python bench/bench_coupling_gain.py --spec coupling coupling_ext coupling_s2 coupling_fusion \
#       coupling_scratch --out sweeps/results/coupling-all/gain.json
description: Coupling study - VINet scratch trained to convergence (16 epochs; issue 18).
base:
  - conf/experiment/cls5.yaml
profile: cpu_smoke
choices:
  condition:
    paper/rho0: {set: {data.init_args.sources: out/coupling/paper_rho0, data.init_args.terrains: paper_material, data.init_args.label_table: sim_eq1_material}}
    paper/rho1: {set: {data.init_args.sources: out/coupling/paper_rho1, data.init_args.terrains: paper_material, data.init_args.label_table: sim_eq1_material}}
    s2/rho0: {set: {data.init_args.sources: out/coupling/s2_rho0, data.init_args.terrains: sampled_s2, data.init_args.label_table: sampled_s2_eq1}}
    s2/rho1: {set: {data.init_args.sources: out/coupling/s2_rho1, data.init_args.terrains: sampled_s2, data.init_args.label_table: sampled_s2_eq1}}
  model:
    vinet_16ep: {set: {trainer.max_epochs: 16}}
grid:
  - {condition: [paper/rho1, paper/rho0, s2/rho1, s2/rho0], model: [vinet_16ep]}
seeds: [0, 1, 2]
objective: {metric: val/acc, direction: maximize}
intermediate: val/acc
pruner: none
retries: 1
table:
  rows: [condition, model]
  metrics: [test/acc_unknown, val/acc]
  labels: {condition: Condition, model: Model, test/acc_unknown: Accuracy (unknown), val/acc: Val acc (known)}
  caption: Coupling study - VINet scratch at 16 epochs (issue 18)
