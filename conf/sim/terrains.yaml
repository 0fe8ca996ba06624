# Terrain catalogue of the simulated world: appearance and behaviour are independent knobs.
#
# visual: a procedural texture family (fibers | noise | blades | clumps | chips | stones |
#   chips_stones | tiles), an RGB palette (0-255; the first colour is the base), the feature
#   scale in metres (fibre tuft, blade length, chip length, stone diameter, tile edge) and a
#   variation in [0, 1] (how much colour and brightness change within the terrain).
# physical: track-terrain interaction (see src/vinet_lightning/sim/physics.py)
#   rolling_resistance  f_r: rolling-resistance force = f_r * W (Wong)
#   slip                longitudinal slip at zero traction (fraction of track speed lost)
#   slip_gain           extra slip per unit normalised traction |F| / (W/2)
#   turning_resistance  mu_t: turning-resistance moment M_r = mu_t * W * L / 4
#   icr_expansion       chi >= 1: omega = (V_r - V_l) / (chi * B)   (Mandow et al. 2007)
#   deadband            extra duty (static friction) before a track moves on this ground
#   roughness           displacement PSD G_d(n) = level * 1e-6 * (n / 0.1)^-waviness  [m^3]
#                       (ISO 8608 form, levels for a small robot), for n in [n_min, n_max]
#                       cycles/m; the spectrum is zero outside (cut-offs)
#   compliance          0 hard (the body rings at a high natural frequency, little damping)
#                       .. 1 soft (low natural frequency, strongly damped)
#
# Unknown terrains deliberately resemble some known terrain physically; which one they are
# navigated as is decided later by tracking error (the paper's eq. 1), never here.

black_carpet:
  description: dense low-pile black carpet (indoor)
  visual: {family: fibers, colors: [[34, 34, 37], [52, 50, 54], [22, 22, 26]], scale_m: 0.004, variation: 0.25}
  physical:
    rolling_resistance: 0.06
    slip: 0.02
    slip_gain: 0.10
    turning_resistance: 0.42
    icr_expansion: 1.75
    deadband: 0.06
    roughness: {level: 1.0, waviness: 2.0, n_min: 0.5, n_max: 60.0}
    compliance: 0.45

concrete:
  description: brushed outdoor concrete
  visual: {family: noise, colors: [[158, 156, 150], [128, 126, 121], [182, 180, 174]], scale_m: 0.01, variation: 0.35}
  physical:
    rolling_resistance: 0.025
    slip: 0.01
    slip_gain: 0.05
    turning_resistance: 0.28
    icr_expansion: 1.40
    deadband: 0.03
    roughness: {level: 30.0, waviness: 2.0, n_min: 0.5, n_max: 80.0}
    compliance: 0.0

grass:
  description: natural lawn grass on uneven ground
  visual: {family: blades, colors: [[62, 96, 38], [88, 128, 52], [48, 72, 30], [112, 120, 60], [82, 70, 45]], scale_m: 0.03, variation: 0.6}
  physical:
    rolling_resistance: 0.12
    slip: 0.07
    slip_gain: 0.3
    turning_resistance: 0.2
    icr_expansion: 1.15
    deadband: 0.07
    roughness: {level: 500.0, waviness: 2.2, n_min: 0.5, n_max: 25.0}
    compliance: 0.75

soil:
  description: compacted bare soil with clods
  visual: {family: clumps, colors: [[112, 84, 60], [92, 68, 48], [138, 108, 80], [74, 56, 42]], scale_m: 0.03, variation: 0.5}
  physical:
    rolling_resistance: 0.15
    slip: 0.07
    slip_gain: 0.3
    turning_resistance: 0.32
    icr_expansion: 1.55
    deadband: 0.07
    roughness: {level: 1100.0, waviness: 2.0, n_min: 0.5, n_max: 40.0}
    compliance: 0.45

mulch:
  description: loose wood-chip mulch
  visual: {family: chips, colors: [[122, 74, 42], [150, 96, 56], [96, 60, 36], [170, 120, 76], [60, 40, 28]], scale_m: 0.035, variation: 0.55}
  physical:
    rolling_resistance: 0.22
    slip: 0.10
    slip_gain: 0.35
    turning_resistance: 0.25
    icr_expansion: 1.30
    deadband: 0.09
    roughness: {level: 2600.0, waviness: 2.1, n_min: 0.5, n_max: 45.0}
    compliance: 0.85

green_carpet:
  description: green needle-felt carpet (looks unlike black carpet, behaves like it)
  visual: {family: fibers, colors: [[46, 112, 70], [62, 134, 86], [34, 92, 56]], scale_m: 0.006, variation: 0.3}
  physical:
    rolling_resistance: 0.065
    slip: 0.025
    slip_gain: 0.12
    turning_resistance: 0.4
    icr_expansion: 1.70
    deadband: 0.06
    roughness: {level: 1.5, waviness: 2.0, n_min: 0.5, n_max: 60.0}
    compliance: 0.4

rocky_surface:
  description: hard ground with embedded large stones
  visual: {family: stones, colors: [[120, 116, 108], [150, 144, 134], [96, 92, 86], [170, 162, 148], [84, 76, 66]], scale_m: 0.09, variation: 0.5}
  physical:
    rolling_resistance: 0.04
    slip: 0.02
    slip_gain: 0.10
    turning_resistance: 0.3
    icr_expansion: 1.45
    deadband: 0.04
    roughness: {level: 3200.0, waviness: 2.0, n_min: 0.5, n_max: 30.0}
    compliance: 0.05

wood_rocks:
  description: wood chips mixed with stones
  visual: {family: chips_stones, colors: [[130, 84, 50], [110, 106, 98], [156, 104, 64], [140, 134, 122], [70, 50, 36]], scale_m: 0.05, variation: 0.55}
  physical:
    rolling_resistance: 0.19
    slip: 0.09
    slip_gain: 0.32
    turning_resistance: 0.28
    icr_expansion: 1.35
    deadband: 0.08
    roughness: {level: 3600.0, waviness: 2.0, n_min: 0.5, n_max: 40.0}
    compliance: 0.6

asphalt:
  description: dark asphalt road surface
  visual: {family: noise, colors: [[62, 62, 64], [44, 44, 46], [96, 94, 92]], scale_m: 0.004, variation: 0.3}
  physical:
    rolling_resistance: 0.03
    slip: 0.012
    slip_gain: 0.06
    turning_resistance: 0.31
    icr_expansion: 1.45
    deadband: 0.035
    roughness: {level: 120.0, waviness: 2.0, n_min: 0.5, n_max: 80.0}
    compliance: 0.0

small_rocks:
  description: loose pea gravel
  visual: {family: stones, colors: [[168, 156, 138], [132, 124, 112], [190, 180, 162], [110, 100, 90], [150, 130, 108]], scale_m: 0.016, variation: 0.55}
  physical:
    rolling_resistance: 0.14
    slip: 0.07
    slip_gain: 0.28
    turning_resistance: 0.31
    icr_expansion: 1.50
    deadband: 0.07
    roughness: {level: 1500.0, waviness: 1.6, n_min: 0.5, n_max: 80.0}
    compliance: 0.3

smooth_tiles:
  description: glazed indoor floor tiles (slippery)
  visual: {family: tiles, colors: [[206, 200, 188], [186, 180, 170], [150, 146, 140]], scale_m: 0.3, variation: 0.2}
  physical:
    rolling_resistance: 0.02
    slip: 0.03
    slip_gain: 0.20
    turning_resistance: 0.16
    icr_expansion: 1.10
    deadband: 0.03
    roughness: {level: 3.0, waviness: 2.0, n_min: 0.5, n_max: 60.0}
    compliance: 0.0

artificial_grass:
  description: artificial turf (looks like grass, behaves like carpet)
  visual: {family: blades, colors: [[58, 140, 56], [72, 158, 66], [48, 122, 48], [90, 170, 80]], scale_m: 0.025, variation: 0.25}
  physical:
    rolling_resistance: 0.07
    slip: 0.025
    slip_gain: 0.14
    turning_resistance: 0.4
    icr_expansion: 1.65
    deadband: 0.06
    roughness: {level: 4.0, waviness: 2.0, n_min: 0.5, n_max: 60.0}
    compliance: 0.5
