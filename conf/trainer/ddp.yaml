# Scale-out fragment: DDP over all GPUs of this node (NCCL). On CPU use ddp_cpu.yaml (gloo).
# Many nodes: add --trainer.num_nodes N and start one process per node with torchrun/SLURM.
# The batch size is per process: the effective batch is batch_size x devices x num_nodes.
trainer:
  strategy: ddp
  devices: auto
  sync_batchnorm: true        # torch's SyncBatchNorm needs GPU tensors
  use_distributed_sampler: true
