# Navigation labels derived by eq. (1) (written by `python -m vinet_lightning.nav label`; do not edit by hand).
# evidence: RMSE (m) of each known controller, pooled over all runs on that terrain.
name: sim_eq1
source: 'eq. (1) over simulator tracking runs (6 references x 1 seeds: straight, circle,
  figure_eight, lane_change, s_curve, tight_circle; controllers out/controllers)'
classes:
- black_carpet
- concrete
- grass
- soil
- mulch
labels:
  black_carpet: black_carpet
  concrete: concrete
  grass: grass
  soil: soil
  mulch: mulch
  green_carpet: black_carpet
  rocky_surface: concrete
  wood_rocks: mulch
  asphalt: concrete
  small_rocks: soil
  smooth_tiles: concrete
  artificial_grass: black_carpet
evidence:
  green_carpet:
    black_carpet:
      overall: 0.003994
      longitudinal: 0.00208
      lateral: 0.00341
      runs: 6
    concrete:
      overall: 0.020987
      longitudinal: 0.013578
      lateral: 0.016003
      runs: 6
    grass:
      overall: 0.045548
      longitudinal: 0.012611
      lateral: 0.043767
      runs: 6
    soil:
      overall: 0.019417
      longitudinal: 0.013484
      lateral: 0.013971
      runs: 6
    mulch:
      overall: 0.04195
      longitudinal: 0.020812
      lateral: 0.036424
      runs: 6
  rocky_surface:
    black_carpet:
      overall: 0.013128
      longitudinal: 0.006609
      lateral: 0.011343
      runs: 6
    concrete:
      overall: 0.004605
      longitudinal: 0.004181
      lateral: 0.001929
      runs: 6
    grass:
      overall: 0.029245
      longitudinal: 0.012707
      lateral: 0.02634
      runs: 6
    soil:
      overall: 0.019914
      longitudinal: 0.019643
      lateral: 0.003269
      runs: 6
    mulch:
      overall: 0.035385
      longitudinal: 0.027096
      lateral: 0.022758
      runs: 6
  wood_rocks:
    black_carpet:
      overall: 0.026838
      longitudinal: 0.019583
      lateral: 0.018351
      runs: 6
    concrete:
      overall: 0.030322
      longitudinal: 0.029999
      lateral: 0.004415
      runs: 6
    grass:
      overall: 0.023782
      longitudinal: 0.015631
      lateral: 0.017925
      runs: 6
    soil:
      overall: 0.011945
      longitudinal: 0.00609
      lateral: 0.010276
      runs: 6
    mulch:
      overall: 0.009454
      longitudinal: 0.004572
      lateral: 0.008275
      runs: 6
  asphalt:
    black_carpet:
      overall: 0.013479
      longitudinal: 0.008626
      lateral: 0.010358
      runs: 6
    concrete:
      overall: 0.003822
      longitudinal: 0.002515
      lateral: 0.002878
      runs: 6
    grass:
      overall: 0.032355
      longitudinal: 0.014383
      lateral: 0.028982
      runs: 6
    soil:
      overall: 0.021815
      longitudinal: 0.021552
      lateral: 0.003377
      runs: 6
    mulch:
      overall: 0.038206
      longitudinal: 0.028793
      lateral: 0.025114
      runs: 6
  small_rocks:
    black_carpet:
      overall: 0.01849
      longitudinal: 0.012485
      lateral: 0.013638
      runs: 6
    concrete:
      overall: 0.023473
      longitudinal: 0.023268
      lateral: 0.003096
      runs: 6
    grass:
      overall: 0.026818
      longitudinal: 0.011203
      lateral: 0.024366
      runs: 6
    soil:
      overall: 0.005679
      longitudinal: 0.002685
      lateral: 0.005004
      runs: 6
    mulch:
      overall: 0.019164
      longitudinal: 0.011019
      lateral: 0.01568
      runs: 6
  smooth_tiles:
    black_carpet:
      overall: 0.024259
      longitudinal: 0.009406
      lateral: 0.022361
      runs: 6
    concrete:
      overall: 0.017554
      longitudinal: 0.003045
      lateral: 0.017288
      runs: 6
    grass:
      overall: 0.018017
      longitudinal: 0.01761
      lateral: 0.003807
      runs: 6
    soil:
      overall: 0.027448
      longitudinal: 0.022156
      lateral: 0.016203
      runs: 6
    mulch:
      overall: 0.031619
      longitudinal: 0.031247
      lateral: 0.004838
      runs: 6
  artificial_grass:
    black_carpet:
      overall: 0.004486
      longitudinal: 0.002259
      lateral: 0.003876
      runs: 6
    concrete:
      overall: 0.020608
      longitudinal: 0.01402
      lateral: 0.015105
      runs: 6
    grass:
      overall: 0.044184
      longitudinal: 0.012307
      lateral: 0.042436
      runs: 6
    soil:
      overall: 0.018439
      longitudinal: 0.012898
      lateral: 0.013177
      runs: 6
    mulch:
      overall: 0.040749
      longitudinal: 0.020347
      lateral: 0.035306
      runs: 6
