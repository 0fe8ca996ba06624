"""Pure nn.Modules of VINet (image branch, IMU branch, fusion, head) and the SVM-PCA baseline."""

from __future__ import annotations

from vinet_lightning.models.backbone import create_backbone, load_backbone_weights
from vinet_lightning.models.config import VINetConfig
from vinet_lightning.models.fusion import ConcatFusion, LearnedWeightFusion
from vinet_lightning.models.image_branch import ImageBranch
from vinet_lightning.models.imu_attention import IMUAttention
from vinet_lightning.models.imu_branch import IMUBranch
from vinet_lightning.models.imu_spectral import SpectralIMUEncoder
from vinet_lightning.models.svm_pca import SVMPCAConfig, build_svm_pca, imu_window_features
from vinet_lightning.models.vinet import VINet, build_vinet

__all__ = [
    "ConcatFusion",
    "IMUAttention",
    "IMUBranch",
    "ImageBranch",
    "LearnedWeightFusion",
    "SVMPCAConfig",
    "SpectralIMUEncoder",
    "VINet",
    "VINetConfig",
    "build_svm_pca",
    "build_vinet",
    "create_backbone",
    "imu_window_features",
    "load_backbone_weights",
]
