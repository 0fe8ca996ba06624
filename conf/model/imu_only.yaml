# Baseline: the IMU branch of VINet with the FC head ("IMU Branch" rows of the tables).
model:
  net:
    modality: imu
