# VINet with modality dropout (not in the paper): in training, a third of the samples reach the
# fused head with only one branch's features (image or IMU, equally likely), so the head cannot
# lean on the image branch alone — the evidence run's candidate for unknown-terrain generalisation.
model:
  net:
    modality_dropout: 0.33
