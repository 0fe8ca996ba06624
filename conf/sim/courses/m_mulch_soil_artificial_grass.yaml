# The paper's navigation test in the material world (conf/sim/materials.yaml paper_like): mulch,
# soil (known) and artificial grass (unknown; eq. (1) labels it) as materials.
description: mulch -> soil -> artificial grass strips crossed along x (world mulch_soil_artificial_grass)
world: m_mulch_soil_artificial_grass   # strips x in [0,4) m_mulch, [4,8) m_soil, [8,12) m_artificial_grass
start: [-1.0, 0.0, 0.0]              # every reference starts here, heading +x, on concrete
references:                          # vinet_lightning.control.reference.ReferenceSpec, placed at start
  straight:    {shape: straight, speed: 0.3, length: 14.0}
  slalom:      {shape: s_curve, speed: 0.3, length: 14.0, offset: 0.5, loops: 4}
  lane_change: {shape: lane_change, speed: 0.3, length: 14.0, offset: 1.2}
seeds: [0, 1, 2]                     # odometry noise and the oracle's patch samples
baselines: [m_black_carpet, m_mulch]
labels: sim_eq1_material              # terrain -> controller for the oracle
oracle:                              # vinet_lightning.nav.predictors.OracleSettings
  rate_hz: 10.0                      # classifier rate
  lookahead_m: 0.3                   # patch centre ahead of base_link
  patch_m: 0.5                       # random point in this patch: mixed answers at boundaries
  error_rate: 0.0                    # extra random misclassifications
settle_s: 1.0                        # keep driving this long after the reference stops
