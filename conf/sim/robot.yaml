# The simulated tracked robot (the paper's: 390 x 270 x 145 mm, 40 mm tracks, one 12 V DC
# motor with 5 kg*cm rated torque per side) and its sensors. Units: SI (m, s, kg, rad, N*m).

body:
  length: 0.39              # m
  width: 0.27               # m (outer track edges)
  height: 0.145             # m
  track_width: 0.04         # m, so the track gauge B = width - track_width = 0.23 m
  track_contact_length: 0.33  # m, L: ground contact of one track
  wheel_contact_length: 0.05  # m, road-wheel scale through which short bumps reach the body
  short_bump_gain: 0.35     # share of profile content shorter than L that still reaches the body
  link_pitch: 0.035         # m, track link spacing (excites v / p Hz)
  link_vibration: 0.15      # m/s^2 peak at 0.5 m/s on hard ground
  mass: 7.0                 # kg with computer, sensors and battery
  sprocket_radius: 0.03     # m

motor:                      # per track, values at the sprocket (gearbox included)
  battery_voltage: 12.0     # V at duty 1
  no_load_speed: 25.0       # rad/s at 12 V (0.75 m/s track speed)
  stall_torque: 2.0         # N*m at 12 V (rated 5 kg*cm = 0.49 N*m is about a quarter)
  inertia: 0.006            # kg*m^2, rotor + gearbox + half the robot mass reflected to the sprocket
  deadband: 0.04            # duty needed to overcome the drivetrain's own friction
  max_duty: 1.0             # saturation of |duty|

suspension:                 # body on tracks on ground: a 2nd-order filter set by compliance
  natural_freq_hard: 28.0   # Hz on rigid ground (rings)
  natural_freq_soft: 6.0    # Hz on fully compliant ground
  damping_hard: 0.08        # damping ratio on rigid ground
  damping_soft: 0.6         # on fully compliant ground

imu:                        # a 3DM-GX5-25 class MEMS unit (datasheet-level values)
  rate_hz: 200.0
  mount_xyz: [0.0, 0.0, 0.10]   # m in base_link (axes aligned with base_link)
  accel_noise_density: 2.5e-4   # m/s^2/sqrt(Hz)  (25 ug/sqrt(Hz))
  gyro_noise_density: 8.7e-5    # rad/s/sqrt(Hz)  (0.005 deg/s/sqrt(Hz))
  accel_bias_sigma: 0.004       # m/s^2, turn-on bias per log
  gyro_bias_sigma: 0.0005       # rad/s, turn-on bias per log
  accel_bias_instability: 4.0e-4  # m/s^2 (0.04 mg), random walk scale
  gyro_bias_instability: 3.9e-5   # rad/s (8 deg/h)
  motor_vibration: 0.04         # m/s^2 rms broadband drivetrain vibration at full track speed

camera:                     # a C920-like webcam looking ahead and down
  width: 640                # px (1280 x 720 for the real sensor; smaller renders faster)
  height: 360
  hfov_deg: 70.0
  mount_xyz: [0.12, 0.0, 0.40]  # m in base_link (base_link lies on the ground plane)
  pitch_deg: 38.0           # down from the horizontal
  rate_hz: 5.0
  jpeg_quality: 88
  exposure_s: 0.012         # motion blur length = speed * exposure
  motion_blur: true
  noise_sigma: 2.0          # sensor noise, in 8-bit units
  min_ray_below_horizon_deg: 3.0   # the top image row must look at least this far below the horizon

texture:
  resolution_m: 0.002       # m per texture pixel
  tile_px: 1024             # textures repeat every tile_px * resolution_m metres

lighting:                   # per log, drawn from these ranges; drifts slowly within a log
  gain: [0.7, 1.3]
  white_balance: 0.12       # per-channel gain spread
  drift: 0.05               # slow brightness drift amplitude within a log
  shadow_strength: [0.0, 0.45]  # soft world-fixed shadows (0: overcast)

rates:
  physics_hz: 200.0
  control_hz: 20.0
  odom_hz: 50.0

odom:                       # localization noise on the published twist (pose is exact)
  v_noise: 0.005            # m/s
  w_noise: 0.01             # rad/s

nominal:                    # the terrain-agnostic inverse kinematics that maps cmd_vel to PWM
  icr_expansion: 1.4
  track_speed_at_full_duty: 0.72   # m/s
  deadband: 0.07
