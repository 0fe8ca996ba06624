# VINet as in the paper (Implementation Details): every field of VINetConfig / LossConfig.
# Loaded as defaults by `python -m vinet_lightning`; experiments and profiles override parts.
model:
  net:
    num_classes: null         # the data's: its terrain catalog + split decide the classes
    modality: both            # both | image | imu
    backbone: efficientnet_b0 # any timm model name
    pretrained: "off"         # "off" | timm | lite0_pypi | path/to/weights.(pth|safetensors)
    # the data's, one home (the datamodule's preprocessing and channels, conf/data/): null takes
    # them when training starts; the checkpoint, registry and bundle then carry them in its spec
    patch_size: null          # the patch side (conf/data: patch.size_px)
    imu_dims: null            # C (data.init_args.imu_channels: 6 = IMU, 8 = IMU + PWM, 6 + k)
    window: null              # D (conf/data: window)
    sample_rate: 0.8333333333333334  # f_s = 5/6 of eq. (3)
    shared_dim: 256           # d (paper: 256 and 512)
    attn_dim: 64
    imu_hidden: 32
    head_hidden: 128
    dropout: 0.2
    denoise: true             # eq. (3); false = plain attention (ablation)
    learned_weighting: true   # false = concatenation (ablation)
    imu_encoder: attention    # attention (eq. 2-3) | spectral (Hamming spectra + CNN; spectral_* below)
    spectral_frame: 40
    spectral_hop: 20
    spectral_filters: 32
    spectral_blocks: 2
    modality_dropout: 0.0     # > 0: in training, zero one branch's features for this share of samples
  loss:
    inter_ce: true            # CE on each branch's intermediate head
    shared_embedding: true    # MSE of eq. (6) between F_img and F_imu
    ce_weight: 1.0
    inter_ce_weight: 1.0
    mse_weight: 1.0
    label_smoothing: 0.0
  lr: 3.0e-4                  # Adam
  lr_decay: 0.95              # ExponentialLR per epoch
  weight_decay: 0.0
