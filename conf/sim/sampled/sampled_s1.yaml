# Written by `python -m vinet_lightning.sim catalog`; do not edit by hand.
catalog: sampled_s1
seed: 1
materials:
  s1_k0_loose_organic:
    structure: loose_organic
    element_size_m: 0.0194
    looseness: 0.5691
    veg_height_m: 0.0
    veg_density: 0.0
    moisture: 0.3038
    polish: 0.0057
    hue_deg: -6.8665
    brightness: 1.2623
  s1_k1_loose_mineral:
    structure: loose_mineral
    element_size_m: 0.0135
    looseness: 0.6084
    veg_height_m: 0.0
    veg_density: 0.0
    moisture: 0.0529
    polish: 0.0403
    hue_deg: -9.7184
    brightness: 1.0422
  s1_k2_bound_aggregate:
    structure: bound_aggregate
    element_size_m: 0.0989
    looseness: 0.0419
    veg_height_m: 0.0
    veg_density: 0.0
    moisture: 0.3011
    polish: 0.4981
    hue_deg: -14.5757
    brightness: 0.365
  s1_k3_mixed_organic_mineral:
    structure: mixed_organic_mineral
    element_size_m: 0.0207
    looseness: 0.7028
    veg_height_m: 0.0
    veg_density: 0.0
    moisture: 0.1548
    polish: 0.0376
    hue_deg: 2.6278
    brightness: 1.214
  s1_k4_cohesive_clods:
    structure: cohesive_clods
    element_size_m: 0.0378
    looseness: 0.3609
    veg_height_m: 0.0
    veg_density: 0.0
    moisture: 0.6629
    polish: 0.0603
    hue_deg: 4.7968
    brightness: 0.7446
  s1_u0_loose_mineral:
    structure: loose_mineral
    element_size_m: 0.0189
    looseness: 0.439
    veg_height_m: 0.0
    veg_density: 0.0
    moisture: 0.0679
    polish: 0.1853
    hue_deg: 12.7111
    brightness: 0.7855
  s1_u1_mixed_organic_mineral:
    structure: mixed_organic_mineral
    element_size_m: 0.0423
    looseness: 0.5326
    veg_height_m: 0.0
    veg_density: 0.0
    moisture: 0.761
    polish: 0.0356
    hue_deg: -0.8764
    brightness: 1.1633
  s1_u2_bound_aggregate:
    structure: bound_aggregate
    element_size_m: 0.0107
    looseness: 0.0316
    veg_height_m: 0.0
    veg_density: 0.0
    moisture: 0.3631
    polish: 0.4392
    hue_deg: -11.9908
    brightness: 0.9533
  s1_u3_mixed_organic_mineral:
    structure: mixed_organic_mineral
    element_size_m: 0.0656
    looseness: 0.506
    veg_height_m: 0.0
    veg_density: 0.0
    moisture: 0.2625
    polish: 0.0541
    hue_deg: -18.6948
    brightness: 0.8288
  s1_u4_bound_aggregate:
    structure: bound_aggregate
    element_size_m: 0.0134
    looseness: 0.1034
    veg_height_m: 0.0
    veg_density: 0.0
    moisture: 0.1014
    polish: 0.4826
    hue_deg: -10.2946
    brightness: 0.9973
  s1_u5_loose_mineral:
    structure: loose_mineral
    element_size_m: 0.0064
    looseness: 0.6512
    veg_height_m: 0.0
    veg_density: 0.0
    moisture: 0.1786
    polish: 0.1496
    hue_deg: 11.4806
    brightness: 1.24
