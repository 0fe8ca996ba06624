# BorealTC, nested protocol, stage 1 of 2: the model selection. For each outer fold (5-fold by_log
# split of both protocols, data.init_args.fold), the training logs of that fold (train + val) are
# split again into 2 inner folds (data.init_args.inner_folds / inner_fold; the outer test logs
# are in no split, so the choice never reads them); each candidate trains on one inner fold's
# training logs and is scored on its held-out inner fold (test/acc). Stage 2,
# sweeps/borealtc_nested.yaml, takes per outer fold the candidate with the best mean inner
# accuracy, retrains it with 3 seeds on the whole training split and tests it on the outer fold.
# The training seed of this stage is the split seed (0), as the selection always was.
# Import first (make borealtc does it all), then:
#   python -m vinet_lightning.sweep run borealtc_nested_inner
#   python -m vinet_lightning.sweep run borealtc_nested
description: BorealTC nested protocol, model selection - spectral IMU branch candidates on 2 inner folds of each outer training split.
base:
  - conf/experiment/borealtc.yaml
profile: null
choices:
  candidate:
    f16e8: {config: conf/experiment/borealtc_f16e8.yaml}
    f32e12: {config: conf/experiment/borealtc_f32e12.yaml}
  protocol:
    protocol: {set: {data.init_args.sources: out/borealtc/partitions}}
    by_log: {set: {data.init_args.sources: out/borealtc/runs}}
fixed:
  data.init_args.seed: 0                # the fold assignment, the same for every seed
  data.init_args.folds: 5
  data.init_args.inner_folds: 2
  trainer.enable_model_summary: false
  trainer.num_sanity_val_steps: 0
  trainer.logger.init_args.log_model: false
grid:
  - {protocol: [protocol, by_log], data.init_args.fold: [0, 1, 2, 3, 4],
     candidate: [f16e8, f32e12], data.init_args.inner_fold: [0, 1]}
seeds: [0]
objective: {metric: val/acc, direction: maximize}
intermediate: val/acc
pruner: none
retries: 0
table:
  rows: [protocol, data.init_args.fold, candidate]
  cols: [data.init_args.inner_fold]
  metrics: [test/acc]
  labels: {protocol: Protocol, data.init_args.fold: Outer fold, candidate: Candidate, data.init_args.inner_fold: Inner fold, test/acc: Inner test accuracy}
  caption: BorealTC nested protocol - inner-fold accuracy of each candidate per outer fold
