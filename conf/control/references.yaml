# Reference trajectories (vinet_lightning.control.reference.ReferenceSpec) at the robot's scale
# (390 x 270 mm, about 0.3 m/s). Each starts and ends at rest (trapezoidal speed profile).
references:
  straight:      {shape: straight, speed: 0.3, length: 4.0}
  circle:        {shape: circle, speed: 0.3, radius: 1.0}
  figure_eight:  {shape: figure_eight, speed: 0.25, radius: 1.5}
  lane_change:   {shape: lane_change, speed: 0.3, length: 4.0, offset: 0.5}
  s_curve:       {shape: s_curve, speed: 0.3, length: 4.0, offset: 0.4}
  tight_circle:  {shape: circle, speed: 0.25, radius: 0.6}
