# The agreement check of the nested BorealTC protocol through LightningCLI + sweep specs (issue
# 29): sweeps/borealtc_nested_inner.yaml restricted to ONE outer fold (by_log, fold 1: the
# cheapest fold of the committed result, 8-epoch candidate chosen there), with the same
# candidates and settings; sweeps/borealtc_nested_check.yaml is its refit. Its result:
# sweeps/results/borealtc-nested/check_by_log_f1.json.
description: BorealTC nested protocol check, model selection - by_log outer fold 1 only.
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
  - {protocol: [by_log], data.init_args.fold: [1], candidate: [f16e8, f32e12],
     data.init_args.inner_fold: [0, 1]}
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
