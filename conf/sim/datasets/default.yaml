# The default dataset (paper-sized): 3 perception logs per perception terrain (11 x 3 x 149 =
# 4,917 camera frames at 5 Hz), artificial grass and two multi-terrain worlds for transitions,
# and one 90 s random-PWM excitation log per known terrain (1,800 {S, u} pairs at 20 Hz).
name: default
description: paper-sized dataset over all 12 terrains plus GP excitation logs
seed: 0
groups:
  - kind: perception
    terrains: [black_carpet, concrete, grass, soil, mulch, green_carpet, rocky_surface,
               wood_rocks, asphalt, small_rocks, smooth_tiles]
    count: 3
    duration_s: 29.6
    driver: wander
  - kind: perception
    terrains: [artificial_grass]
    count: 1
    duration_s: 29.6
    driver: wander
  - kind: perception
    worlds: [transition, patchwork]
    count: 1
    duration_s: 30.0
    driver: wander
  - kind: excitation
    terrains: [black_carpet, concrete, grass, soil, mulch]
    count: 1
    duration_s: 90.0
    driver: excite
    camera: false
