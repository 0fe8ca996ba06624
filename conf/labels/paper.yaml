# Navigation-based labels TRANSCRIBED from the paper (VINet, ICRA 2023), appendix Table
# "Terrain labels for known and unknown terrains" (tab:unknown_classes). Not measured here: the
# control issue's label tool writes tables from eq. (1) over our own runs (e.g. sim_eq1.yaml).
name: paper
source: "Table 'Terrain labels' of the paper (transcribed)"
classes: [black_carpet, concrete, grass, soil, mulch]   # navigation classes p0..p4, in order
labels:
  # known terrains: their own class and controller
  black_carpet: black_carpet    # p0 - Carpet
  concrete: concrete            # p1 - Concrete
  grass: grass                  # p2 - Grass
  soil: soil                    # p3 - Soil
  mulch: mulch                  # p4 - Mulch
  # unknown terrains: the known-terrain controller with the least tracking error
  green_carpet: black_carpet    # p0 - Carpet
  rocky_surface: concrete       # p1 - Concrete
  wood_rocks: mulch             # p4 - Mulch
  asphalt: soil                 # p3 - Soil
  small_rocks: soil             # p3 - Soil
  smooth_tiles: concrete        # p1 - Concrete
  artificial_grass: black_carpet  # p0 - Carpet (navigation only, not in the perception benchmark)
