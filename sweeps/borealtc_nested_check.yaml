# The refit of the agreement check (see sweeps/borealtc_nested_check_inner.yaml): by_log outer
# fold 1, the candidate its inner folds choose, 3 seeds.
description: BorealTC nested protocol check, refit - by_log outer fold 1, 3 seeds.
base:
  - conf/experiment/borealtc.yaml
profile: null
select:
  spec: borealtc_nested_check_inner
  choice: candidate
  by: [protocol, data.init_args.fold]
  metric: test/acc
  direction: maximize
fixed:
  data.init_args.seed: 0
  data.init_args.folds: 5
  trainer.enable_model_summary: false
  trainer.num_sanity_val_steps: 0
  trainer.logger.init_args.log_model: false
grid:
  - {protocol: [by_log], data.init_args.fold: [1]}
seeds: [0, 1, 2]
objective: {metric: val/acc, direction: maximize}
intermediate: val/acc
pruner: none
retries: 0
table:
  rows: [protocol, data.init_args.fold, candidate]
  metrics: [test/acc]
  labels: {protocol: Protocol, candidate: Chosen candidate, data.init_args.fold: Outer fold, test/acc: Test accuracy}
  caption: BorealTC nested protocol - test accuracy per outer fold of the candidate its inner folds chose
