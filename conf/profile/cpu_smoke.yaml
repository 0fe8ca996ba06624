# A few minutes on 2 CPU cores (`make train`): the paper's network with a small backbone.
# Choice: mobilenetv3_small_050 (about 1/10 of EfficientNet-B0's compute at 128 px) on the same
# 128 x 128 patches, so the data cache and every other setting stay the paper's; 4 epochs,
# batch 32, no loader worker processes (the cached batches load in ~60 ms, a worker would only
# compete for the 2 cores). Results are for checking the pipeline, not for tables. On a shared
# or 2-core CPU run with OMP_NUM_THREADS=1: two intra-op threads fighting other processes for
# the cores made a training step 5-10x slower here.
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
    num_workers: 0
