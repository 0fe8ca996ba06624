# A small dataset for `make demo`, in the material world (conf/sim/materials.yaml): the paper's
# terrains as materials (catalog paper_material), look and mechanics from one material (coupling
# material, rho 1), every terrain's hue, wetness and brightness varied per log. 2 x 16 s per
# perception terrain (all 11, so cls5 has unknown terrains to test on; two logs so that by-log
# and block splits have a second look of each terrain), one transition, and 90 s random-PWM
# excitation per known terrain (1,800 {S, u} pairs, as the default profile).
name: demo
description: small material-world dataset for the demo and integration tests
seed: 0
coupling: material
rho: 1.0
appearance: per_log
catalog: paper_material
groups:
  - kind: perception
    terrains_from: classified
    count: 2
    duration_s: 16.0
    driver: wander
  - kind: perception
    worlds: [m_transition]
    count: 1
    duration_s: 10.0
    driver: wander
  - kind: excitation
    terrains_from: known
    count: 1
    duration_s: 90.0
    driver: excite
    camera: false
