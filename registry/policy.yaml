# What a model version needs before `python -m vinet_lightning.registry promote` gives it an alias.
# One entry per alias; an alias not listed here has no rule. Rules (all optional):
#   metrics_min / metrics_max: {run metric: bound}     the training run's logged metrics
#   metrics_min_over: {run metric: other run metric}  the first must exceed the second
#   per_class_min: {metric prefix: bound}              <prefix>/<class> for every class predicted
#   tracking_rmse_max_m: bound                         each controller on its own terrain
#                                                      (controllers.json tracking_rmse, metres)
#   controllers_required: true                         no alias for a version without controllers
# `promote` prints every rule with the version's value; `--force` overrides (recorded as a tag).
champion:
  description: what the robot runs
  controllers_required: true
  metrics_min:
    test/acc_unknown: 0.60      # unknown terrains against their navigation labels (cls5 test)
    val/balanced_acc: 0.80
  metrics_min_over:             # better than always answering the commonest class
    test/acc_unknown: test/majority_baseline
  per_class_min:
    val/acc: 0.70               # every known terrain (navigation class) on its own
  tracking_rmse_max_m: 0.05
candidate:
  description: worth a field test
  metrics_min:
    val/acc: 0.50
