# Why VINet pre-trained gains nothing over its branches (issue 18: "if VINet pre-trained does not
# beat both branches at rho 1, find out why"), run as its own study. Written 2026-12-17 after the
# coupling, coupling_ext and coupling_s2 cells had run, before any cell of this spec ran.
#
# What the earlier studies showed: (a) the attention IMU network is weak (known val/acc 0.39-0.43
# against SVM-PCA's 0.54-0.78); the spectral encoder fixes that on the paper-like catalog (0.957,
# unknown 0.664, the best single model); (b) VINet pre-trained with the spectral encoder still
# scores below that IMU branch (0.527 / 0.554 at rho 1 / 0), and below or on par with the image;
# (c) the image alone identifies every known terrain (val/acc 1.000), so a fused head fitted on
# the known terrains can ignore the IMU.
# HYPOTHESIS: the fused head follows the image because on the training terrains nothing asks
# for the IMU (a shortcut), not because the fusion cannot use it.
# PREDICTIONS (do not edit after the first cell ran):
#   F1  With modality dropout (conf/model/modality_dropout.yaml: a third of the training samples
#       reach the fused head with one branch only) VINet pre-trained (spectral IMU) scores higher
#       on the unknown terrains than without it, per seed, at rho 1 and at rho 0, on both
#       catalogs (paper-like, s2).
#   F2  With modality dropout its accuracy is at least the better branch's at rho 1
#       (G = acc - max(acc(IMU spectral), acc(image pre-trained)) with an interval reaching 0
#       or above), on both catalogs.
#   F3  Silencing the IMU (bench/bench_modality_reliance.py) costs the dropout model more
#       unknown-terrain accuracy than it costs the model trained without dropout.
# If F1 fails, the shortcut is not the (only) reason and the fusion itself is suspect.
#
# Datasets: out/coupling/paper_rho{0,1} (sweeps/coupling.yaml) and out/coupling/s2_rho{0,1}
# (sweeps/coupling_s2.yaml). The paper-like catalog's imu_spectral and vinet_pre_spectral cells ran
# in sweeps/coupling_ext.yaml (same datasets, seeds and so splits); image_pre in coupling.yaml and
# coupling_s2.yaml. Pool them:
#   make sweep SWEEP=coupling_fusion
#   python bench/bench_coupling_gain.py --spec coupling coupling_ext coupling_s2 coupling_fusion \
#       --out sweeps/results/coupling-all/gain.json
description: Coupling study - why the fused head follows the image (modality dropout, spectral IMU; issue 18).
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
    # as in sweeps/coupling_ext.yaml (at 30 Hz: 0.4 s frames every 0.2 s)
    imu_spectral: {config: [conf/model/imu_only.yaml], set: {trainer.max_epochs: 16, model.net.imu_encoder: spectral, model.net.spectral_frame: 12, model.net.spectral_hop: 6}}
    vinet_pre_spectral: {config: [conf/model/pretrained_lite0.yaml], set: {model.net.imu_encoder: spectral, model.net.spectral_frame: 12, model.net.spectral_hop: 6}}
    vinet_pre_spectral_mdrop: {config: [conf/model/pretrained_lite0.yaml, conf/model/modality_dropout.yaml], set: {model.net.imu_encoder: spectral, model.net.spectral_frame: 12, model.net.spectral_hop: 6}}
grid:
  - {condition: [paper/rho1, paper/rho0], model: [vinet_pre_spectral_mdrop]}
  - {condition: [s2/rho1, s2/rho0], model: [imu_spectral, vinet_pre_spectral, vinet_pre_spectral_mdrop]}
seeds: [0, 1, 2]
objective: {metric: val/acc, direction: maximize}
intermediate: val/acc
pruner: none
retries: 1
table:
  rows: [condition, model]
  metrics: [test/acc_unknown, val/acc]
  labels: {condition: Condition, model: Model, test/acc_unknown: Accuracy (unknown), val/acc: Val acc (known)}
  caption: Coupling study - why the fused head follows the image (issue 18)
