# BorealTC: the SVM-PCA baseline (models.svm_pca defaults) on the 5 outer folds of both protocols,
# the same folds as the nested protocol (sweeps/borealtc_nested*.yaml), 10 IMU channels, the
# published protocol's preprocessing. One seed: the SVM is deterministic. `make borealtc` runs it
# and reports it beside the nested rows:
#   python -m vinet_lightning.sweep run borealtc_svm
description: BorealTC - SVM-PCA on the 5 outer folds of both protocols (the nested protocol's baseline).
base:
  - conf/experiment/borealtc.yaml
profile: null
choices:
  model:
    svm: {command: svm}
  protocol:
    protocol: {set: {data.init_args.sources: out/borealtc/partitions}}
    by_log: {set: {data.init_args.sources: out/borealtc/runs}}
fixed:
  data.init_args.seed: 0
  data.init_args.folds: 5
  trainer.logger.init_args.log_model: false
grid:
  - {model: [svm], protocol: [protocol, by_log], data.init_args.fold: [0, 1, 2, 3, 4]}
seeds: [0]
objective: {metric: val/acc, direction: maximize}
pruner: none
retries: 0
table:
  rows: [protocol, model]
  cols: [data.init_args.fold]
  metrics: [test/acc]
  labels: {protocol: Protocol, model: Model, data.init_args.fold: Fold, test/acc: Test accuracy}
  caption: BorealTC SVM-PCA test accuracy per outer fold
