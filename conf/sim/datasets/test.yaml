# The smallest dataset: used by the tests (two short perception logs, one excitation log).
name: test
description: tiny dataset for tests
seed: 0
groups:
  - kind: perception
    terrains: [concrete, mulch]
    count: 1
    duration_s: 2.0
    driver: wander
  - kind: excitation
    terrains: [grass]
    count: 1
    duration_s: 4.0
    driver: excite
    camera: false
