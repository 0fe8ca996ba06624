# Two terrains side by side: concrete for x < 0, grass for x >= 0, with an irregular edge.
description: concrete and grass side by side (a transition at x = 0)
default: concrete
bounds: [-8.0, 8.0, -6.0, 6.0]
regions:
  - {terrain: grass, rect: [0.0, 20.0, -20.0, 20.0]}
start: [-1.5, 0.0, 0.0]
edge_noise_m: 0.04
