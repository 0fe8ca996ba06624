# mulch_soil_artificial_grass.yaml in the material world (conf/sim/materials.yaml paper_like).
description: mulch, soil and artificial-grass strips (materials) in a row along x
default: m_concrete
bounds: [-2.0, 14.0, -3.5, 3.5]
regions:
  - {terrain: m_mulch, rect: [0.0, 4.0, -2.5, 2.5]}
  - {terrain: m_soil, rect: [4.0, 8.0, -2.5, 2.5]}
  - {terrain: m_artificial_grass, rect: [8.0, 12.0, -2.5, 2.5]}
start: [-1.0, 0.0, 0.0]
edge_noise_m: 0.03
