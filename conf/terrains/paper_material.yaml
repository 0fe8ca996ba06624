# The paper's benchmark in the material world: the same 5 known + 6 unknown terrains (+ artificial
# grass), each simulated from its material (conf/sim/materials.yaml `paper_like`), so look and
# mechanics share one cause. Score it against the simulator's own eq. (1) labels of these
# terrains (`nav label --controllers ... --out ...`), never against conf/labels/paper.yaml.
name: paper_material
description: the paper's terrains as materials (sim only; m_<terrain>)
known: [m_black_carpet, m_concrete, m_grass, m_soil, m_mulch]
unknown: [m_green_carpet, m_rocky_surface, m_wood_rocks, m_asphalt, m_small_rocks, m_smooth_tiles]
nav_only: [m_artificial_grass]
colors:
  m_black_carpet: "#2b2b2b"
  m_concrete: "#9e9e9e"
  m_grass: "#3f9b35"
  m_soil: "#7a5230"
  m_mulch: "#a0522d"
  m_green_carpet: "#2e8b57"
  m_rocky_surface: "#6d6a62"
  m_wood_rocks: "#b08a5a"
  m_asphalt: "#4a4a4f"
  m_small_rocks: "#8c8479"
  m_smooth_tiles: "#d8d4c8"
  m_artificial_grass: "#7ccf5a"
