# The paper's recipe (Implementation Details): batch 128, 200 epochs, Adam 3e-4, decay 0.95,
# EfficientNet-B0 on 128 x 128 patches, D = 60, f_s = 5/6, d = 256. Meant for a GPU.
trainer:
  max_epochs: 200
  accelerator: auto
  precision: 32-true
model:
  net:
    backbone: efficientnet_b0
    patch_size: 128
    shared_dim: 256
  lr: 3.0e-4
  lr_decay: 0.95
data:
  init_args:
    batch_size: 128
