# The eq. (1) table of the sampled catalog sampled_s1 (conf/terrains/sampled_s1.yaml): written by
#   nav fit --catalog sampled_s1 --out out/sampled_s1/controllers (excitation simulated by nav fit)
#   + nav label --controllers out/sampled_s1/controllers --out conf/labels/sampled_s1_eq1.yaml
# (2026-12-17, for the coupling study's s1 conditions); rerun those to refresh it.
# Navigation labels derived by eq. (1) (written by `python -m vinet_lightning.nav label`; do not edit by hand).
# evidence: RMSE (m) of each known controller, pooled over all runs on that terrain.
name: sampled_s1_eq1
source: 'eq. (1) over simulator tracking runs (6 references x 1 seeds: straight, circle,
  figure_eight, lane_change, s_curve, tight_circle; controllers out/sampled_s1/controllers)'
catalog: sampled_s1
classes:
- s1_k0_loose_organic
- s1_k1_loose_mineral
- s1_k2_bound_aggregate
- s1_k3_mixed_organic_mineral
- s1_k4_cohesive_clods
labels:
  s1_k0_loose_organic: s1_k0_loose_organic
  s1_k1_loose_mineral: s1_k1_loose_mineral
  s1_k2_bound_aggregate: s1_k2_bound_aggregate
  s1_k3_mixed_organic_mineral: s1_k3_mixed_organic_mineral
  s1_k4_cohesive_clods: s1_k4_cohesive_clods
  s1_u0_loose_mineral: s1_k4_cohesive_clods
  s1_u1_mixed_organic_mineral: s1_k4_cohesive_clods
  s1_u2_bound_aggregate: s1_k2_bound_aggregate
  s1_u3_mixed_organic_mineral: s1_k0_loose_organic
  s1_u4_bound_aggregate: s1_k2_bound_aggregate
  s1_u5_loose_mineral: s1_k0_loose_organic
evidence:
  s1_u0_loose_mineral:
    s1_k0_loose_organic:
      overall: 0.005814
      longitudinal: 0.005124
      lateral: 0.002747
      runs: 6
    s1_k1_loose_mineral:
      overall: 0.006845
      longitudinal: 0.005868
      lateral: 0.003525
      runs: 6
    s1_k2_bound_aggregate:
      overall: 0.01307
      longitudinal: 0.010681
      lateral: 0.007532
      runs: 6
    s1_k3_mixed_organic_mineral:
      overall: 0.009503
      longitudinal: 0.008935
      lateral: 0.003236
      runs: 6
    s1_k4_cohesive_clods:
      overall: 0.003076
      longitudinal: 0.002543
      lateral: 0.001731
      runs: 6
  s1_u1_mixed_organic_mineral:
    s1_k0_loose_organic:
      overall: 0.004766
      longitudinal: 0.001926
      lateral: 0.00436
      runs: 6
    s1_k1_loose_mineral:
      overall: 0.005698
      longitudinal: 0.002198
      lateral: 0.005258
      runs: 6
    s1_k2_bound_aggregate:
      overall: 0.01657
      longitudinal: 0.015286
      lateral: 0.006395
      runs: 6
    s1_k3_mixed_organic_mineral:
      overall: 0.006528
      longitudinal: 0.004396
      lateral: 0.004825
      runs: 6
    s1_k4_cohesive_clods:
      overall: 0.004287
      longitudinal: 0.003243
      lateral: 0.002803
      runs: 6
  s1_u2_bound_aggregate:
    s1_k0_loose_organic:
      overall: 0.017884
      longitudinal: 0.016488
      lateral: 0.006927
      runs: 6
    s1_k1_loose_mineral:
      overall: 0.018553
      longitudinal: 0.017029
      lateral: 0.007363
      runs: 6
    s1_k2_bound_aggregate:
      overall: 0.003967
      longitudinal: 0.003151
      lateral: 0.002409
      runs: 6
    s1_k3_mixed_organic_mineral:
      overall: 0.020936
      longitudinal: 0.019858
      lateral: 0.006632
      runs: 6
    s1_k4_cohesive_clods:
      overall: 0.015155
      longitudinal: 0.013531
      lateral: 0.006825
      runs: 6
  s1_u3_mixed_organic_mineral:
    s1_k0_loose_organic:
      overall: 0.002565
      longitudinal: 0.001978
      lateral: 0.001632
      runs: 6
    s1_k1_loose_mineral:
      overall: 0.003174
      longitudinal: 0.002292
      lateral: 0.002196
      runs: 6
    s1_k2_bound_aggregate:
      overall: 0.018685
      longitudinal: 0.015598
      lateral: 0.010287
      runs: 6
    s1_k3_mixed_organic_mineral:
      overall: 0.005097
      longitudinal: 0.004713
      lateral: 0.00194
      runs: 6
    s1_k4_cohesive_clods:
      overall: 0.003411
      longitudinal: 0.003023
      lateral: 0.001581
      runs: 6
  s1_u4_bound_aggregate:
    s1_k0_loose_organic:
      overall: 0.016304
      longitudinal: 0.014921
      lateral: 0.006571
      runs: 6
    s1_k1_loose_mineral:
      overall: 0.017082
      longitudinal: 0.015528
      lateral: 0.00712
      runs: 6
    s1_k2_bound_aggregate:
      overall: 0.002787
      longitudinal: 0.001924
      lateral: 0.002017
      runs: 6
    s1_k3_mixed_organic_mineral:
      overall: 0.019508
      longitudinal: 0.018418
      lateral: 0.006428
      runs: 6
    s1_k4_cohesive_clods:
      overall: 0.013583
      longitudinal: 0.011993
      lateral: 0.006378
      runs: 6
  s1_u5_loose_mineral:
    s1_k0_loose_organic:
      overall: 0.004332
      longitudinal: 0.002233
      lateral: 0.003712
      runs: 6
    s1_k1_loose_mineral:
      overall: 0.005049
      longitudinal: 0.002047
      lateral: 0.004615
      runs: 6
    s1_k2_bound_aggregate:
      overall: 0.018542
      longitudinal: 0.016857
      lateral: 0.007722
      runs: 6
    s1_k3_mixed_organic_mineral:
      overall: 0.005246
      longitudinal: 0.003128
      lateral: 0.004212
      runs: 6
    s1_k4_cohesive_clods:
      overall: 0.004864
      longitudinal: 0.004416
      lateral: 0.002038
      runs: 6
