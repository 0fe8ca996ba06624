# Candidate `f32e12` of the nested BorealTC protocol (sweeps/borealtc_nested*.yaml): the spectral
# encoder with 32 feature maps, trained 12 epochs (conf/experiment/borealtc.yaml's own values,
# stated here so that the candidate does not change when the experiment's defaults do).
trainer:
  max_epochs: 12
model:
  net:
    spectral_filters: 32
