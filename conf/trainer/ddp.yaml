# Scale-out fragment: DDP over all GPUs of this node (gloo on CPU, NCCL on GPU).
# Many nodes: add --trainer.num_nodes N and start one process per node with torchrun/SLURM.
# The batch size is per process: the effective batch is batch_size x devices x num_nodes.
trainer:
  strategy: ddp
  devices: auto
  sync_batchnorm: true
  use_distributed_sampler: true
