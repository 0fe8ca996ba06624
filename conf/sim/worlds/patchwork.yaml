# All 12 terrains as 4 m x 4 m patches (4 columns x 3 rows): transitions everywhere.
description: every terrain as a 4 m patch, for perception across transitions
default: concrete
bounds: [0.0, 16.0, 0.0, 12.0]
regions:
  - {terrain: black_carpet, rect: [0.0, 4.0, 0.0, 4.0]}
  - {terrain: concrete, rect: [4.0, 8.0, 0.0, 4.0]}
  - {terrain: grass, rect: [8.0, 12.0, 0.0, 4.0]}
  - {terrain: soil, rect: [12.0, 16.0, 0.0, 4.0]}
  - {terrain: mulch, rect: [0.0, 4.0, 4.0, 8.0]}
  - {terrain: green_carpet, rect: [4.0, 8.0, 4.0, 8.0]}
  - {terrain: rocky_surface, rect: [8.0, 12.0, 4.0, 8.0]}
  - {terrain: wood_rocks, rect: [12.0, 16.0, 4.0, 8.0]}
  - {terrain: asphalt, rect: [0.0, 4.0, 8.0, 12.0]}
  - {terrain: small_rocks, rect: [4.0, 8.0, 8.0, 12.0]}
  - {terrain: smooth_tiles, rect: [8.0, 12.0, 8.0, 12.0]}
  - {terrain: artificial_grass, rect: [12.0, 16.0, 8.0, 12.0]}
start: [2.0, 6.0, 0.0]
edge_noise_m: 0.05
