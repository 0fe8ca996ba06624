# The on-robot runtime (python -m vinet_lightning.runtime): sensor faults and degraded modes.
# The model, rates, preprocessing, scheduler and controllers come from the bundle's manifest.
sensor_timeout_s: 0.5        # no camera frame (or IMU sample) for this long: the sensor is stale;
                             #   the last class is held
fallback_after_s: 1.5        # stale this long: the scheduler's conservative controller, reduced speed
fallback_speed: 0.5          # reduced speed: the reference is followed at this fraction of its speed
stop_after_s: 3.0            # stale this long: safe stop (decelerate to zero within the NMPC's du bounds)
step_budget_s: null          # a control step longer than this is an overrun (null: the control period)
threads: 1                   # torch intra-op threads for perception (the robot's batch-1 case)
nmpc_solver: compiled        # compiled (the bundle's .so where it loads; a step it does not converge on is
                             #   solved by the portable one, counted as nmpc_compiled_fallback) | portable
backend: torchscript         # perception: torchscript | onnxruntime (fastest on this CPU) | pt2 (torch.export)
