# Force CPU (CI, laptops).
trainer:
  accelerator: cpu
  devices: 1
