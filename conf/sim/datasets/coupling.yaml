# One dataset of the coupling study (sweeps/coupling.yaml), sized for this 2-core machine: 2 logs
# x 16 s per classified terrain of the catalog (162 frames per terrain at 5 Hz) and 90 s of
# random-PWM excitation per known terrain. Coupling, rho and catalog come from the command line:
#   python -m vinet_lightning.sim dataset --profile coupling --catalog paper_material \
#       --coupling material --rho 0.5 --out out/coupling/paper_rho0.5 --workers 2
name: coupling
description: coupling-study dataset (catalog, coupling and rho from the command line)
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
  - kind: excitation
    terrains_from: known
    count: 1
    duration_s: 90.0
    driver: excite
    camera: false
