# A few minutes on 2 CPU cores (`make train`): the paper's network with a small backbone.
# Choice: mobilenetv3_small_050 (about 1/10 of EfficientNet-B0's compute at 128 px) on the same
# 128 x 128 patches, so the data cache and every other setting stay the paper's; 4 epochs,
# batch 32. Results are for checking the pipeline, not for tables.
trainer:
  max_epochs: 4
  accelerator: cpu
  devices: 1
  log_every_n_steps: 5
  enable_model_summary: false
model:
  net:
    backbone: mobilenetv3_small_050
  lr_decay: 0.95
data:
  init_args:
    batch_size: 32
