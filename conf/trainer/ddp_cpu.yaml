# DDP over CPU processes (gloo): the scale-out path without a GPU (tests, CI, a many-core box).
#   python -m vinet_lightning fit --config conf/experiment/synthetic.yaml --config conf/trainer/ddp_cpu.yaml
# torch's SyncBatchNorm refuses CPU tensors, so each process keeps its own BatchNorm statistics
# (they are averaged in no way; with equal shards they stay close). The batch size is per process.
trainer:
  strategy: ddp
  accelerator: cpu
  devices: 2
  sync_batchnorm: false
  use_distributed_sampler: true
