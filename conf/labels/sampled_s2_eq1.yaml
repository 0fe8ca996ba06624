# The eq. (1) table of the sampled catalog sampled_s2 (conf/terrains/sampled_s2.yaml): written by
#   nav fit --catalog sampled_s2 --out out/sampled_s2/controllers (excitation simulated by nav fit)
#   + nav label --controllers out/sampled_s2/controllers --out conf/labels/sampled_s2_eq1.yaml --with-known
# (2026-12-17, for the coupling study's s2 conditions); rerun those to refresh it.
# Navigation labels derived by eq. (1) (written by `python -m vinet_lightning.nav label`; do not edit by hand).
# evidence: RMSE (m) of each known controller, pooled over all runs on that terrain.
name: sampled_s2_eq1
source: 'eq. (1) over simulator tracking runs (6 references x 1 seeds: straight, circle,
  figure_eight, lane_change, s_curve, tight_circle; controllers out/sampled_s2/controllers)'
catalog: sampled_s2
classes:
- s2_k0_mixed_organic_mineral
- s2_k1_loose_organic
- s2_k2_manufactured_flat
- s2_k3_vegetation
- s2_k4_cohesive_clods
labels:
  s2_k0_mixed_organic_mineral: s2_k0_mixed_organic_mineral
  s2_k1_loose_organic: s2_k1_loose_organic
  s2_k2_manufactured_flat: s2_k2_manufactured_flat
  s2_k3_vegetation: s2_k3_vegetation
  s2_k4_cohesive_clods: s2_k4_cohesive_clods
  s2_u0_pile: s2_k0_mixed_organic_mineral
  s2_u1_cohesive_clods: s2_k0_mixed_organic_mineral
  s2_u2_vegetation: s2_k3_vegetation
  s2_u3_manufactured_flat: s2_k2_manufactured_flat
  s2_u4_manufactured_flat: s2_k2_manufactured_flat
  s2_u5_loose_organic: s2_k4_cohesive_clods
evidence:
  s2_k0_mixed_organic_mineral:
    s2_k0_mixed_organic_mineral:
      overall: 0.0029
      longitudinal: 0.001789
      lateral: 0.002283
      runs: 6
    s2_k1_loose_organic:
      overall: 0.002758
      longitudinal: 0.001828
      lateral: 0.002065
      runs: 6
    s2_k2_manufactured_flat:
      overall: 0.036137
      longitudinal: 0.029246
      lateral: 0.021227
      runs: 6
    s2_k3_vegetation:
      overall: 0.005984
      longitudinal: 0.004326
      lateral: 0.004135
      runs: 6
    s2_k4_cohesive_clods:
      overall: 0.006417
      longitudinal: 0.003849
      lateral: 0.005135
      runs: 6
  s2_k1_loose_organic:
    s2_k0_mixed_organic_mineral:
      overall: 0.003205
      longitudinal: 0.001953
      lateral: 0.002541
      runs: 6
    s2_k1_loose_organic:
      overall: 0.002916
      longitudinal: 0.001763
      lateral: 0.002323
      runs: 6
    s2_k2_manufactured_flat:
      overall: 0.036662
      longitudinal: 0.030004
      lateral: 0.021068
      runs: 6
    s2_k3_vegetation:
      overall: 0.006364
      longitudinal: 0.004953
      lateral: 0.003996
      runs: 6
    s2_k4_cohesive_clods:
      overall: 0.006605
      longitudinal: 0.004378
      lateral: 0.004946
      runs: 6
  s2_k2_manufactured_flat:
    s2_k0_mixed_organic_mineral:
      overall: 0.023301
      longitudinal: 0.020591
      lateral: 0.010906
      runs: 6
    s2_k1_loose_organic:
      overall: 0.02339
      longitudinal: 0.020829
      lateral: 0.010642
      runs: 6
    s2_k2_manufactured_flat:
      overall: 0.003416
      longitudinal: 0.001821
      lateral: 0.002889
      runs: 6
    s2_k3_vegetation:
      overall: 0.01994
      longitudinal: 0.018467
      lateral: 0.007523
      runs: 6
    s2_k4_cohesive_clods:
      overall: 0.019375
      longitudinal: 0.017831
      lateral: 0.007579
      runs: 6
  s2_k3_vegetation:
    s2_k0_mixed_organic_mineral:
      overall: 0.008001
      longitudinal: 0.003943
      lateral: 0.006962
      runs: 6
    s2_k1_loose_organic:
      overall: 0.007991
      longitudinal: 0.00435
      lateral: 0.006703
      runs: 6
    s2_k2_manufactured_flat:
      overall: 0.026679
      longitudinal: 0.0232
      lateral: 0.013173
      runs: 6
    s2_k3_vegetation:
      overall: 0.003077
      longitudinal: 0.001791
      lateral: 0.002502
      runs: 6
    s2_k4_cohesive_clods:
      overall: 0.002324
      longitudinal: 0.001663
      lateral: 0.001623
      runs: 6
  s2_k4_cohesive_clods:
    s2_k0_mixed_organic_mineral:
      overall: 0.008393
      longitudinal: 0.003739
      lateral: 0.007514
      runs: 6
    s2_k1_loose_organic:
      overall: 0.008334
      longitudinal: 0.004097
      lateral: 0.007258
      runs: 6
    s2_k2_manufactured_flat:
      overall: 0.026629
      longitudinal: 0.023616
      lateral: 0.012305
      runs: 6
    s2_k3_vegetation:
      overall: 0.003768
      longitudinal: 0.002167
      lateral: 0.003083
      runs: 6
    s2_k4_cohesive_clods:
      overall: 0.002802
      longitudinal: 0.001744
      lateral: 0.002194
      runs: 6
  s2_u0_pile:
    s2_k0_mixed_organic_mineral:
      overall: 0.016876
      longitudinal: 0.007498
      lateral: 0.015119
      runs: 6
    s2_k1_loose_organic:
      overall: 0.017315
      longitudinal: 0.007864
      lateral: 0.015426
      runs: 6
    s2_k2_manufactured_flat:
      overall: 0.04591
      longitudinal: 0.026586
      lateral: 0.037429
      runs: 6
    s2_k3_vegetation:
      overall: 0.022658
      longitudinal: 0.006144
      lateral: 0.021809
      runs: 6
    s2_k4_cohesive_clods:
      overall: 0.02322
      longitudinal: 0.005894
      lateral: 0.02246
      runs: 6
  s2_u1_cohesive_clods:
    s2_k0_mixed_organic_mineral:
      overall: 0.003771
      longitudinal: 0.003319
      lateral: 0.001791
      runs: 6
    s2_k1_loose_organic:
      overall: 0.004042
      longitudinal: 0.003715
      lateral: 0.001592
      runs: 6
    s2_k2_manufactured_flat:
      overall: 0.03348
      longitudinal: 0.026188
      lateral: 0.02086
      runs: 6
    s2_k3_vegetation:
      overall: 0.005098
      longitudinal: 0.002578
      lateral: 0.004398
      runs: 6
    s2_k4_cohesive_clods:
      overall: 0.005923
      longitudinal: 0.002309
      lateral: 0.005455
      runs: 6
  s2_u2_vegetation:
    s2_k0_mixed_organic_mineral:
      overall: 0.006554
      longitudinal: 0.004522
      lateral: 0.004743
      runs: 6
    s2_k1_loose_organic:
      overall: 0.006681
      longitudinal: 0.004947
      lateral: 0.004491
      runs: 6
    s2_k2_manufactured_flat:
      overall: 0.028228
      longitudinal: 0.023143
      lateral: 0.016164
      runs: 6
    s2_k3_vegetation:
      overall: 0.002463
      longitudinal: 0.002018
      lateral: 0.001412
      runs: 6
    s2_k4_cohesive_clods:
      overall: 0.002717
      longitudinal: 0.00196
      lateral: 0.001882
      runs: 6
  s2_u3_manufactured_flat:
    s2_k0_mixed_organic_mineral:
      overall: 0.021518
      longitudinal: 0.020397
      lateral: 0.006855
      runs: 6
    s2_k1_loose_organic:
      overall: 0.021648
      longitudinal: 0.020628
      lateral: 0.006567
      runs: 6
    s2_k2_manufactured_flat:
      overall: 0.006307
      longitudinal: 0.002447
      lateral: 0.005813
      runs: 6
    s2_k3_vegetation:
      overall: 0.018358
      longitudinal: 0.018088
      lateral: 0.003134
      runs: 6
    s2_k4_cohesive_clods:
      overall: 0.017696
      longitudinal: 0.01744
      lateral: 0.002999
      runs: 6
  s2_u4_manufactured_flat:
    s2_k0_mixed_organic_mineral:
      overall: 0.022135
      longitudinal: 0.020399
      lateral: 0.008593
      runs: 6
    s2_k1_loose_organic:
      overall: 0.022251
      longitudinal: 0.020639
      lateral: 0.008316
      runs: 6
    s2_k2_manufactured_flat:
      overall: 0.00397
      longitudinal: 0.002009
      lateral: 0.003425
      runs: 6
    s2_k3_vegetation:
      overall: 0.018821
      longitudinal: 0.018168
      lateral: 0.004915
      runs: 6
    s2_k4_cohesive_clods:
      overall: 0.018197
      longitudinal: 0.017529
      lateral: 0.004883
      runs: 6
  s2_u5_loose_organic:
    s2_k0_mixed_organic_mineral:
      overall: 0.007966
      longitudinal: 0.00291
      lateral: 0.007416
      runs: 6
    s2_k1_loose_organic:
      overall: 0.007852
      longitudinal: 0.00323
      lateral: 0.007157
      runs: 6
    s2_k2_manufactured_flat:
      overall: 0.02803
      longitudinal: 0.024826
      lateral: 0.013014
      runs: 6
    s2_k3_vegetation:
      overall: 0.003682
      longitudinal: 0.002279
      lateral: 0.002892
      runs: 6
    s2_k4_cohesive_clods:
      overall: 0.002697
      longitudinal: 0.001865
      lateral: 0.001948
      runs: 6
