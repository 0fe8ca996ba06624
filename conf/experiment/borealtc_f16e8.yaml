# Candidate `f16e8` of the nested BorealTC protocol (sweeps/borealtc_nested*.yaml): the spectral
# encoder with 16 feature maps, trained 8 epochs. A fragment after conf/experiment/borealtc.yaml:
#   python -m vinet_lightning fit --config conf/experiment/borealtc.yaml \
#       --config conf/experiment/borealtc_f16e8.yaml
trainer:
  max_epochs: 8
model:
  net:
    spectral_filters: 16
