# Table "cls11_comp" of the paper: SVM-PCA, IMU branch, image branch and VINet with all 11
# perception terrains as classes (split 7:3; test/acc is the paper's "Accuracy"), IMU + PWM.
# Pre-training: see cls5_comparison.yaml (EfficientNet-Lite0 ImageNet weights, a core dependency).
#   make sweep SWEEP=cls11_comparison [PROFILE=cpu_smoke]
description: Model comparison on 11 known terrains (paper Table cls11_comp).
base:
  - conf/experiment/cls11.yaml
profile: paper
choices:
  model:
    svm: {command: svm}
    imu: {config: [conf/model/imu_only.yaml]}
    image: {config: [conf/model/image_only.yaml]}
    vinet: {}
  pretrained:
    "no": {}
    "yes": {config: [conf/model/pretrained_lite0.yaml]}
grid:
  - {model: [svm]}
  - {model: [imu], model.net.shared_dim: [512, 256]}
  - {model: [image, vinet], pretrained: ["no", "yes"], model.net.shared_dim: [512, 256]}
seeds: [0, 1, 2]
objective: {metric: val/acc, direction: maximize}
intermediate: val/acc
pruner: none
retries: 1
table:
  rows: [model, pretrained, model.net.shared_dim]
  metrics: [test/acc, val/acc]
  labels: {model: Modality, pretrained: Pre-training, model.net.shared_dim: Shared dims, test/acc: Accuracy (test), val/acc: Val acc}
  caption: Model comparison on 11 known terrains (paper Table cls11_comp)
  paper:
    - {where: {model: svm}, value: 0.5943}
    - {where: {model: imu, model.net.shared_dim: 512}, value: 0.7109}
    - {where: {model: imu, model.net.shared_dim: 256}, value: 0.729}
    - {where: {model: image, pretrained: "no", model.net.shared_dim: 512}, value: 0.5481}
    - {where: {model: image, pretrained: "no", model.net.shared_dim: 256}, value: 0.6143}
    - {where: {model: image, pretrained: "yes", model.net.shared_dim: 512}, value: 0.9026}
    - {where: {model: image, pretrained: "yes", model.net.shared_dim: 256}, value: 0.8979}
    - {where: {model: vinet, pretrained: "no", model.net.shared_dim: 512}, value: 0.779}
    - {where: {model: vinet, pretrained: "no", model.net.shared_dim: 256}, value: 0.8348}
    - {where: {model: vinet, pretrained: "yes", model.net.shared_dim: 512}, value: 0.9692}
    - {where: {model: vinet, pretrained: "yes", model.net.shared_dim: 256}, value: 0.9837}
