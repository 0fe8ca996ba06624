# Ablation: no shared-embedding MSE (eq. 6).
model:
  loss:
    shared_embedding: false
