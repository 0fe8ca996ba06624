# Ablation: no cross-entropy on the branches' intermediate heads.
model:
  loss:
    inter_ce: false
