# The material world's eq. (1) table (catalog paper_material): written by
#   nav fit --logs <demo dataset> --catalog paper_material + nav label --references circle lane_change figure_eight
# (make demo's steps 3-4, out/demo_e, 2026-12-17); rerun those to refresh it.
# Navigation labels derived by eq. (1) (written by `python -m vinet_lightning.nav label`; do not edit by hand).
# evidence: RMSE (m) of each known controller, pooled over all runs on that terrain.
name: sim_eq1_material
source: 'eq. (1) over simulator tracking runs (3 references x 1 seeds: circle, lane_change,
  figure_eight; controllers out/demo_e/controllers)'
catalog: paper_material
classes:
- m_black_carpet
- m_concrete
- m_grass
- m_soil
- m_mulch
labels:
  m_black_carpet: m_black_carpet
  m_concrete: m_concrete
  m_grass: m_grass
  m_soil: m_soil
  m_mulch: m_mulch
  m_green_carpet: m_black_carpet
  m_rocky_surface: m_concrete
  m_wood_rocks: m_mulch
  m_asphalt: m_concrete
  m_small_rocks: m_grass
  m_smooth_tiles: m_concrete
  m_artificial_grass: m_soil
evidence:
  m_green_carpet:
    m_black_carpet:
      overall: 0.004645
      longitudinal: 0.002819
      lateral: 0.003691
      runs: 3
    m_concrete:
      overall: 0.026304
      longitudinal: 0.020271
      lateral: 0.016763
      runs: 3
    m_grass:
      overall: 0.014751
      longitudinal: 0.004452
      lateral: 0.014063
      runs: 3
    m_soil:
      overall: 0.012777
      longitudinal: 0.003761
      lateral: 0.012211
      runs: 3
    m_mulch:
      overall: 0.014962
      longitudinal: 0.00837
      lateral: 0.012403
      runs: 3
  m_rocky_surface:
    m_black_carpet:
      overall: 0.015438
      longitudinal: 0.011661
      lateral: 0.010116
      runs: 3
    m_concrete:
      overall: 0.007593
      longitudinal: 0.007005
      lateral: 0.00293
      runs: 3
    m_grass:
      overall: 0.009587
      longitudinal: 0.009265
      lateral: 0.002462
      runs: 3
    m_soil:
      overall: 0.054017
      longitudinal: 0.053995
      lateral: 0.001526
      runs: 3
    m_mulch:
      overall: 1.13601
      longitudinal: 0.98006
      lateral: 0.574458
      runs: 3
  m_wood_rocks:
    m_black_carpet:
      overall: 0.014725
      longitudinal: 0.005716
      lateral: 0.013571
      runs: 3
    m_concrete:
      overall: 0.024905
      longitudinal: 0.024716
      lateral: 0.003066
      runs: 3
    m_grass:
      overall: 0.007753
      longitudinal: 0.007668
      lateral: 0.001141
      runs: 3
    m_soil:
      overall: 0.007347
      longitudinal: 0.007191
      lateral: 0.001505
      runs: 3
    m_mulch:
      overall: 0.002989
      longitudinal: 0.002764
      lateral: 0.001138
      runs: 3
  m_asphalt:
    m_black_carpet:
      overall: 0.020807
      longitudinal: 0.016637
      lateral: 0.012495
      runs: 3
    m_concrete:
      overall: 0.002857
      longitudinal: 0.001548
      lateral: 0.002402
      runs: 3
    m_grass:
      overall: 0.015303
      longitudinal: 0.014898
      lateral: 0.0035
      runs: 3
    m_soil:
      overall: 0.01489
      longitudinal: 0.014555
      lateral: 0.003138
      runs: 3
    m_mulch:
      overall: 0.023421
      longitudinal: 0.023245
      lateral: 0.002866
      runs: 3
  m_small_rocks:
    m_black_carpet:
      overall: 0.014368
      longitudinal: 0.002784
      lateral: 0.014096
      runs: 3
    m_concrete:
      overall: 0.019385
      longitudinal: 0.019292
      lateral: 0.001898
      runs: 3
    m_grass:
      overall: 0.003375
      longitudinal: 0.002974
      lateral: 0.001594
      runs: 3
    m_soil:
      overall: 0.00392
      longitudinal: 0.002815
      lateral: 0.002728
      runs: 3
    m_mulch:
      overall: 0.007535
      longitudinal: 0.00692
      lateral: 0.002981
      runs: 3
  m_smooth_tiles:
    m_black_carpet:
      overall: 0.026815
      longitudinal: 0.017726
      lateral: 0.020121
      runs: 3
    m_concrete:
      overall: 0.015728
      longitudinal: 0.003568
      lateral: 0.015317
      runs: 3
    m_grass:
      overall: 0.022396
      longitudinal: 0.016799
      lateral: 0.014811
      runs: 3
    m_soil:
      overall: 0.021968
      longitudinal: 0.016556
      lateral: 0.01444
      runs: 3
    m_mulch:
      overall: 0.028271
      longitudinal: 0.025024
      lateral: 0.013155
      runs: 3
  m_artificial_grass:
    m_black_carpet:
      overall: 0.017833
      longitudinal: 0.009573
      lateral: 0.015046
      runs: 3
    m_concrete:
      overall: 0.00965
      longitudinal: 0.008289
      lateral: 0.004941
      runs: 3
    m_grass:
      overall: 0.009437
      longitudinal: 0.007752
      lateral: 0.005381
      runs: 3
    m_soil:
      overall: 0.009437
      longitudinal: 0.00741
      lateral: 0.005842
      runs: 3
    m_mulch:
      overall: 0.017121
      longitudinal: 0.016145
      lateral: 0.005696
      runs: 3
