# The paper's navigation test: three strips crossed in a row (x), on paved surroundings.
# Strips: mulch x in [0, 4), soil [4, 8), artificial grass [8, 12); y in [-2.5, 2.5].
description: mulch, soil and artificial-grass strips in a row along x
default: concrete
bounds: [-2.0, 14.0, -3.5, 3.5]
regions:
  - {terrain: mulch, rect: [0.0, 4.0, -2.5, 2.5]}
  - {terrain: soil, rect: [4.0, 8.0, -2.5, 2.5]}
  - {terrain: artificial_grass, rect: [8.0, 12.0, -2.5, 2.5]}
start: [-1.0, 0.0, 0.0]
edge_noise_m: 0.03
