# BorealTC, nested protocol, stage 2 of 2: the refit. Per outer fold (protocol x
# data.init_args.fold), the candidate whose mean inner-fold test accuracy in the study of
# sweeps/borealtc_nested_inner.yaml is best (ties: the first listed) is retrained with 3 seeds on
# the outer fold's whole training split (train + val logs; val picks the epoch) and tested on the
# outer fold's test logs. The candidates' definitions come from that spec. Refused until every
# inner cell of the outer folds here is complete. Then the report:
#   python -m vinet_lightning.sweep run borealtc_nested
#   python -m vinet_lightning.sweep.analysis borealtc --out sweeps/results/borealtc-nested
# (the committed figures of sweeps/results/borealtc-nested/ came from the old bench script; the
# report reads fold files, see that folder's README.md).
description: BorealTC nested protocol, refit - the candidate chosen on inner folds, 3 seeds per outer fold.
base:
  - conf/experiment/borealtc.yaml
profile: null
select:
  spec: borealtc_nested_inner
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
  - {protocol: [protocol, by_log], data.init_args.fold: [0, 1, 2, 3, 4]}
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
