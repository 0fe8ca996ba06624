# The demo's policy (`make demo`, step 8): the demo trains for minutes on a small simulated
# dataset, so its bars are low; registry/policy.yaml holds the real ones.
champion:
  description: the demo's champion
  controllers_required: true
  metrics_min:
    val/acc: 0.25               # better than chance (0.2 for 5 classes)
    test/acc_unknown: 0.0       # measured: the rule fails if the test step did not run
  tracking_rmse_max_m: 0.05     # each controller on its own terrain, measured by `nav fit` (controllers.json)
