# The demo's policy (`make demo`, step 7): the demo trains for minutes on a small simulated
# dataset, so its bars are low; registry/policy.yaml holds the real ones. A version the champion
# rules refuse becomes vinet@candidate (no rule here), and the demo's steps 8-10 use that.
champion:
  description: the demo's champion
  controllers_required: true
  metrics_min:
    val/acc: 0.25               # better than chance (0.2 for 5 classes)
  metrics_min_over:             # the unknown terrains: better than always answering the
    test/acc_unknown: test/majority_baseline  # commonest class (missing if the test did not run)
  tracking_rmse_max_m: 0.05     # each controller on its own terrain, measured by `nav fit` (controllers.json)
