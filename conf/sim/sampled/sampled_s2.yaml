# Written by `python -m vinet_lightning.sim catalog`; do not edit by hand.
catalog: sampled_s2
seed: 2
materials:
  s2_k0_mixed_organic_mineral:
    structure: mixed_organic_mineral
    element_size_m: 0.0364
    looseness: 0.7025
    veg_height_m: 0.0
    veg_density: 0.0
    moisture: 0.0706
    polish: 0.0004
    hue_deg: -3.2484
    brightness: 0.7843
  s2_k1_loose_organic:
    structure: loose_organic
    element_size_m: 0.0595
    looseness: 0.6932
    veg_height_m: 0.0
    veg_density: 0.0
    moisture: 0.1065
    polish: 0.0341
    hue_deg: 0.7984
    brightness: 0.8436
  s2_k2_manufactured_flat:
    structure: manufactured_flat
    element_size_m: 0.3226
    looseness: 0.0292
    veg_height_m: 0.0
    veg_density: 0.0
    moisture: 0.1971
    polish: 0.6642
    hue_deg: 142.9515
    brightness: 0.6722
  s2_k3_vegetation:
    structure: vegetation
    element_size_m: 0.0085
    looseness: 0.5362
    veg_height_m: 0.1483
    veg_density: 0.331
    moisture: 0.2235
    polish: 0.2299
    hue_deg: 12.2093
    brightness: 1.2011
  s2_k4_cohesive_clods:
    structure: cohesive_clods
    element_size_m: 0.0421
    looseness: 0.4724
    veg_height_m: 0.0
    veg_density: 0.0
    moisture: 0.8627
    polish: 0.1798
    hue_deg: -10.6817
    brightness: 0.9752
  s2_u0_pile:
    structure: pile
    element_size_m: 0.0056
    looseness: 0.3361
    veg_height_m: 0.0
    veg_density: 0.0
    moisture: 0.1621
    polish: 0.0107
    hue_deg: 111.6388
    brightness: 0.7921
  s2_u1_cohesive_clods:
    structure: cohesive_clods
    element_size_m: 0.0525
    looseness: 0.5827
    veg_height_m: 0.0
    veg_density: 0.0
    moisture: 0.0838
    polish: 0.0239
    hue_deg: 8.9417
    brightness: 1.0328
  s2_u2_vegetation:
    structure: vegetation
    element_size_m: 0.0086
    looseness: 0.5212
    veg_height_m: 0.0268
    veg_density: 0.9881
    moisture: 0.2751
    polish: 0.0793
    hue_deg: 19.7302
    brightness: 0.7747
  s2_u3_manufactured_flat:
    structure: manufactured_flat
    element_size_m: 0.2434
    looseness: 0.0373
    veg_height_m: 0.0
    veg_density: 0.0
    moisture: 0.0968
    polish: 0.465
    hue_deg: 134.5304
    brightness: 0.7954
  s2_u4_manufactured_flat:
    structure: manufactured_flat
    element_size_m: 0.436
    looseness: 0.0404
    veg_height_m: 0.0
    veg_density: 0.0
    moisture: 0.1041
    polish: 0.557
    hue_deg: 47.9252
    brightness: 0.9332
  s2_u5_loose_organic:
    structure: loose_organic
    element_size_m: 0.0391
    looseness: 0.6101
    veg_height_m: 0.0
    veg_density: 0.0
    moisture: 0.8034
    polish: 0.0906
    hue_deg: 6.6382
    brightness: 1.0175
