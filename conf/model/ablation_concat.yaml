# Ablation: concatenation of F_img and F_imu instead of the learned per-channel weighting.
model:
  net:
    learned_weighting: false
