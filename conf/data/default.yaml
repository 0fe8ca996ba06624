# Preprocessing: ROS 2 logs -> cached samples (python -m vinet_lightning.data prepare).
# Every field here enters the cache fingerprint except cache_dir, workers and sidecar paths'
# location (their content is hashed instead); change one and only that config's cache rebuilds.
topics: default              # conf/data/topics/<name>.yaml (or a path): which topic is which
imu_rate_hz: 30.0            # the paper's IMU rate; native IMU is resampled to this
window: 60                   # D, samples per IMU window (2 s at 30 Hz)
filter_order: 4              # Butterworth anti-aliasing low-pass (order)
imu_filter: causal           # causal: forward only (sosfilt), what the robot computes at run time (bundles
                             # need it); zero_phase: sosfiltfilt, no phase lag but ~0.5 s of future data
cutoff_ratio: 0.8            # cut-off = cutoff_ratio * imu_rate_hz / 2 (below the new Nyquist)
max_imu_gap_s: 0.1           # a longer gap between IMU messages splits the series; windows across it are dropped
rotate_imu_to_base: true     # express IMU in base_link using /tf_static (or the topic map's imu_extrinsics)
patch:
  size_px: 128               # output patch side (pixels)
  side_m: 0.5                # metric side of the ground square (0.6 leaves the sim camera's view in turns)
  lookahead_s: 2.0           # the patch centre: where odometry v, w lead in this time ...
  min_lookahead_m: 0.6       # ... with the arc length clamped to these bounds, so slow driving
  max_lookahead_m: 1.0       #     does not put it under the robot nor fast driving out of view
  ground_z: 0.0              # ground plane height in base_link (0: base_link on the ground)
  min_speed: 0.05            # |v| below this (m/s): robot standing still, frame dropped
  jpeg_reduce: true          # decode JPEGs at 1/2, 1/4, 1/8 scale when the patch still gets >= 1.5 source px per patch px
pairing:
  mode: nearest              # nearest: window centred on when odometry passes the patch centre (training)
                             # same_time: window ending at the frame's time: all the robot can compute; train
                             #   with it (--data.init_args.pairing same_time) and the robot sees the training's
                             #   inputs. The model's description records the mode; deploy and the runtime
                             #   note a nearest-trained model (sweep.analysis pairing-skew: what it costs)
  max_distance_m: 0.15       # nearest: the robot must pass within this of the patch centre ...
  max_search_s: 15.0         # ... within this time after the frame; else the frame is dropped
labels:
  sidecar: null              # YAML/CSV mapping log (+ time ranges) -> terrain, for real logs
  drop_mixed: true           # drop a sample whose IMU window spans two terrains
imu_only_stride_s: 0.5       # logs without camera: an IMU-only sample every this many seconds
cache_dir: cache/data        # relative to the current directory (or absolute)
workers: 2                   # logs preprocessed in parallel (processes)
