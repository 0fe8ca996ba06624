# Baseline: the image branch of VINet with the FC head ("IMG Branch" rows of the tables).
model:
  net:
    modality: image
