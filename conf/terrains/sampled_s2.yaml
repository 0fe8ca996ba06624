# Written by `python -m vinet_lightning.sim catalog`; do not edit by hand.
name: sampled_s2
description: sampled from the material prior (conf/sim/materials.yaml), seed 2, 5
  known + 6 unknown (python -m vinet_lightning.sim catalog)
known:
- s2_k0_mixed_organic_mineral
- s2_k1_loose_organic
- s2_k2_manufactured_flat
- s2_k3_vegetation
- s2_k4_cohesive_clods
unknown:
- s2_u0_pile
- s2_u1_cohesive_clods
- s2_u2_vegetation
- s2_u3_manufactured_flat
- s2_u4_manufactured_flat
- s2_u5_loose_organic
nav_only: []
