# A small dataset that records in well under a minute: a few seconds per known terrain, one
# unknown terrain, one transition, and short excitation logs for the known terrains.
name: demo
description: small dataset for the demo and integration tests
seed: 0
groups:
  - kind: perception
    terrains: [black_carpet, concrete, grass, soil, mulch, rocky_surface]
    count: 1
    duration_s: 6.0
    driver: wander
  - kind: perception
    worlds: [transition]
    count: 1
    duration_s: 8.0
    driver: wander
  - kind: excitation
    terrains: [black_carpet, concrete, grass, soil, mulch]
    count: 1
    duration_s: 20.0
    driver: excite
    camera: false
