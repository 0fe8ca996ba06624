# Ablation: the plain attention module instead of the IMU denoising of eq. (3).
model:
  net:
    denoise: false
