# A small dataset for `make demo` (well under a minute with 2 workers): 16 s per perception
# terrain (all 11, so cls5 has unknown terrains to test on), one transition, and 90 s random-PWM
# excitation per known terrain (1,800 {S, u} pairs, as the default profile).
name: demo
description: small dataset for the demo and integration tests
seed: 0
groups:
  - kind: perception
    terrains: [black_carpet, concrete, grass, soil, mulch, green_carpet, rocky_surface,
               wood_rocks, asphalt, small_rocks, smooth_tiles]
    count: 1
    duration_s: 16.0
    driver: wander
  - kind: perception
    worlds: [transition]
    count: 1
    duration_s: 10.0
    driver: wander
  - kind: excitation
    terrains: [black_carpet, concrete, grass, soil, mulch]
    count: 1
    duration_s: 90.0
    driver: excite
    camera: false
