# Written by `python -m vinet_lightning.sim catalog`; do not edit by hand.
name: sampled_s1
description: sampled from the material prior (conf/sim/materials.yaml), seed 1, 5
  known + 6 unknown (python -m vinet_lightning.sim catalog)
known:
- s1_k0_loose_organic
- s1_k1_loose_mineral
- s1_k2_bound_aggregate
- s1_k3_mixed_organic_mineral
- s1_k4_cohesive_clods
unknown:
- s1_u0_loose_mineral
- s1_u1_mixed_organic_mineral
- s1_u2_bound_aggregate
- s1_u3_mixed_organic_mineral
- s1_u4_bound_aggregate
- s1_u5_loose_mineral
nav_only: []
