"""The robot's preprocessing: a log's streams → (ground patch, IMU+PWM window) samples.

The same code makes the training samples (:func:`~vinet_lightning.preprocess.samples.process_log`)
and the robot's own sample at run time (:func:`~vinet_lightning.preprocess.samples.run_time_sample`):
IMU resampling, camera geometry and patches, image decoding, the settings and their fingerprint.
"""

from __future__ import annotations

from vinet_lightning.preprocess.settings import PrepConfig, load_prep_config

__all__ = ["PrepConfig", "load_prep_config"]
