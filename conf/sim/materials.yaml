# Materials: one cause for how a terrain looks and how it drives (src/vinet_lightning/sim/material.py).
#
# A material is: a structure (below), element_size_m (fibre tuft, grain, chip, clod, stone, tile
# edge), looseness (0 bound/firm .. 1 loose/soft), veg_height_m and veg_density (plant cover),
# moisture (0 dry .. 1 wet), polish (0 rough .. 1 glossy), and two nuisance appearance fields that
# change nothing physical: hue_deg (dye, paint, leaf colour) and brightness (albedo of the dye).
# Two fixed maps in material.py derive the texture (sim Visual) and the physics (sim Physical);
# they were written from the facts in SIM-NOTES.md "Materials" before any training run, and are
# never changed because of an accuracy they produce.
#
# `structures`: the prior. Per structure: the texture family its elements draw as, a base palette
# (RGB 0-255, before hue/brightness/moisture), a base colour variation, and the range of every
# field (a sampled catalog draws uniformly inside them; a material outside them is refused).
# `paper_like`: the paper's 12 terrains as materials, simulated as `m_<terrain>`
# (catalog conf/terrains/paper_material.yaml).

physics:
  roughness_traction: true   # roughness under the tracks costs traction at speed (vibration_slip)

per_log:                     # per-log appearance variation (profile `appearance: per_log`), std dev
  hue_deg: 10.0              # white balance / leaf colour from day to day
  moisture: 0.12             # dew, a rain shower drying (appearance only: see material.py)
  brightness: 0.08           # dye fading, dust

structures:
  pile:                      # carpet, felt: fibres on a backing
    family: fibers
    palette: [[118, 72, 70], [138, 90, 88], [98, 58, 56]]   # a dyed fibre; hue_deg turns the dye
    variation: 0.25
    ranges: {element_size_m: [0.002, 0.012], looseness: [0.3, 0.6], veg_height_m: [0.0, 0.0],
             veg_density: [0.0, 0.0], moisture: [0.0, 0.2], polish: [0.0, 0.3],
             hue_deg: [-180.0, 180.0], brightness: [0.4, 1.8]}
  vegetation:                # lawn, meadow, artificial turf: blades over ground
    family: blades
    palette: [[62, 96, 38], [88, 128, 52], [48, 72, 30], [112, 120, 60]]
    variation: 0.6
    ranges: {element_size_m: [0.005, 0.04], looseness: [0.1, 0.6], veg_height_m: [0.02, 0.15],
             veg_density: [0.3, 1.0], moisture: [0.0, 0.8], polish: [0.0, 0.3],
             hue_deg: [-30.0, 30.0], brightness: [0.7, 1.3]}
  bound_aggregate:           # concrete, asphalt, ground with embedded stones
    family: noise            # stones once element_size_m >= 0.04 (see material.py)
    palette: [[150, 148, 142], [122, 120, 115], [176, 174, 168]]
    variation: 0.35
    ranges: {element_size_m: [0.003, 0.12], looseness: [0.0, 0.15], veg_height_m: [0.0, 0.0],
             veg_density: [0.0, 0.0], moisture: [0.0, 0.6], polish: [0.0, 0.5],
             hue_deg: [-20.0, 20.0], brightness: [0.35, 1.3]}
  loose_organic:             # mulch, bark, leaf litter
    family: chips
    palette: [[122, 74, 42], [150, 96, 56], [96, 60, 36], [170, 120, 76], [60, 40, 28]]
    variation: 0.55
    ranges: {element_size_m: [0.01, 0.06], looseness: [0.5, 1.0], veg_height_m: [0.0, 0.0],
             veg_density: [0.0, 0.0], moisture: [0.0, 0.9], polish: [0.0, 0.1],
             hue_deg: [-20.0, 20.0], brightness: [0.7, 1.3]}
  loose_mineral:             # gravel, pebbles, sand
    family: stones
    palette: [[140, 134, 124], [164, 156, 142], [110, 104, 96], [184, 176, 160]]
    variation: 0.45
    ranges: {element_size_m: [0.002, 0.05], looseness: [0.4, 1.0], veg_height_m: [0.0, 0.0],
             veg_density: [0.0, 0.0], moisture: [0.0, 0.8], polish: [0.0, 0.2],
             hue_deg: [-20.0, 20.0], brightness: [0.7, 1.3]}
  mixed_organic_mineral:     # wood chips with stones
    family: chips_stones
    palette: [[130, 84, 50], [110, 106, 98], [156, 104, 64], [140, 134, 122], [70, 50, 36]]
    variation: 0.55
    ranges: {element_size_m: [0.02, 0.08], looseness: [0.4, 0.9], veg_height_m: [0.0, 0.0],
             veg_density: [0.0, 0.0], moisture: [0.0, 0.8], polish: [0.0, 0.1],
             hue_deg: [-20.0, 20.0], brightness: [0.7, 1.3]}
  cohesive_clods:            # bare soil, clay, loam with clods
    family: clumps
    palette: [[112, 84, 60], [92, 68, 48], [138, 108, 80], [74, 56, 42]]
    variation: 0.5
    ranges: {element_size_m: [0.01, 0.06], looseness: [0.2, 0.7], veg_height_m: [0.0, 0.0],
             veg_density: [0.0, 0.0], moisture: [0.0, 0.9], polish: [0.0, 0.2],
             hue_deg: [-20.0, 20.0], brightness: [0.7, 1.3]}
  manufactured_flat:         # tiles, sealed boards
    family: tiles
    palette: [[214, 210, 200], [196, 192, 182], [226, 222, 212]]
    variation: 0.2
    ranges: {element_size_m: [0.1, 0.6], looseness: [0.0, 0.05], veg_height_m: [0.0, 0.0],
             veg_density: [0.0, 0.0], moisture: [0.0, 0.5], polish: [0.3, 1.0],
             hue_deg: [-180.0, 180.0], brightness: [0.5, 1.2]}

# The paper's terrains as materials (descriptions from the paper's photos and SIM-NOTES.md;
# written before any training run). Simulated as m_<name>.
paper_like:
  black_carpet:  {structure: pile, element_size_m: 0.004, looseness: 0.45, moisture: 0.0, polish: 0.1, hue_deg: 0.0, brightness: 0.4}
  concrete:      {structure: bound_aggregate, element_size_m: 0.01, looseness: 0.0, moisture: 0.1, polish: 0.15, brightness: 1.05}
  grass:         {structure: vegetation, element_size_m: 0.02, looseness: 0.35, veg_height_m: 0.06, veg_density: 0.8, moisture: 0.3}
  soil:          {structure: cohesive_clods, element_size_m: 0.03, looseness: 0.45, moisture: 0.3}
  mulch:         {structure: loose_organic, element_size_m: 0.035, looseness: 0.8, moisture: 0.2}
  green_carpet:  {structure: pile, element_size_m: 0.006, looseness: 0.4, moisture: 0.0, polish: 0.1, hue_deg: 140.0, brightness: 0.9}
  rocky_surface: {structure: bound_aggregate, element_size_m: 0.09, looseness: 0.1, moisture: 0.1, polish: 0.05}
  wood_rocks:    {structure: mixed_organic_mineral, element_size_m: 0.05, looseness: 0.7, moisture: 0.2}
  asphalt:       {structure: bound_aggregate, element_size_m: 0.008, looseness: 0.02, moisture: 0.1, polish: 0.2, brightness: 0.45}
  small_rocks:   {structure: loose_mineral, element_size_m: 0.02, looseness: 0.6, moisture: 0.1, polish: 0.1}
  smooth_tiles:  {structure: manufactured_flat, element_size_m: 0.3, looseness: 0.0, moisture: 0.0, polish: 0.8}
  artificial_grass: {structure: vegetation, element_size_m: 0.01, looseness: 0.2, veg_height_m: 0.03, veg_density: 1.0, moisture: 0.0, polish: 0.3, hue_deg: 15.0, brightness: 1.2}
