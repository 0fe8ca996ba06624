# transition.yaml in the material world: m_concrete for x < 0, m_grass for x >= 0.
description: concrete and grass as materials side by side (a transition at x = 0)
default: m_concrete
bounds: [-8.0, 8.0, -6.0, 6.0]
regions:
  - {terrain: m_grass, rect: [0.0, 20.0, -20.0, 20.0]}
start: [-1.5, 0.0, 0.0]
edge_noise_m: 0.04
