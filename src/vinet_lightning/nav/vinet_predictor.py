"""VINet in the loop: camera frame + IMU/PWM window → navigation class → the scheduler.

At each control tick the predictor looks whether a camera frame has become usable (every stream
final up to its time: :meth:`vinet_lightning.sim.live.LiveSensors.ready_s`); if so it builds that
frame's sample from the messages received so far with the training pipeline's own code
(:func:`vinet_lightning.preprocess.samples.run_time_sample`: patch from odometry v, ω and heading,
IMU resampled to ``imu_rate_hz`` through the anti-aliasing filter, PWM held, window ``D``,
``same_time`` pairing: the window ends at the frame's time) and runs it through the one
inference path (:class:`vinet_lightning.perception.Perception` on the checkpoint's
ModelDescription, the raw-input model with the train-split normalisation inside, as the robot
bundle's) and returns the class with the highest score.
Predictions come at the camera rate (5 Hz in the sim), one control tick after each frame.

The predicted classes must be controllers: a cls5 checkpoint's classes are the known terrains.

Preprocessing: a checkpoint of a fit with :class:`~vinet_lightning.data.VINetDataModule` carries
the resolved settings it was trained with (datamodule state ``prep``); the predictor uses them
(patch geometry, IMU rate, window, filter, rotation, topic map), with ``same_time`` pairing
whatever the training's. An older checkpoint without them falls back to ``prep`` (``--prep``) or
conf/data/default.yaml, with a warning. A ``prep`` that contradicts the checkpoint's: UserError.
"""

from __future__ import annotations

import dataclasses
import math
import time
import types
import warnings
from collections import Counter
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from vinet_lightning.artifacts.model import ModelDescription, describe_model
from vinet_lightning.errors import UserError

# the loader lives with the LightningModule (lit/), so that registry/ and deploy/ use it too
from vinet_lightning.lit.checkpoint import load_vinet_checkpoint
from vinet_lightning.perception.backends import warn_once
from vinet_lightning.perception.eager import eager_perception
from vinet_lightning.preprocess.code_digest import code_digest

__all__ = ["VINetPredictor", "load_vinet_checkpoint"]

IMAGE_TYPE = "sensor_msgs/msg/CompressedImage"


def _resolve_prep(path: Path, trained: dict | None, prep):
    """(PrepConfig to use at run time, where it came from) — see the module docstring."""
    from vinet_lightning.errors import ConfigError
    from vinet_lightning.preprocess.settings import (
        RUN_TIME_EXEMPT,
        load_prep_config,
        prep_config_from_resolved,
        setting_at,
        settings_diff,
    )

    if trained is None:
        given = "--prep" if prep is not None else "conf/data/default.yaml"
        warnings.warn(
            f"--ckpt {path}: no preprocessing settings in it (a checkpoint from before they were "
            f"saved); using {given} — its patch geometry, IMU rate, window and filter must be the "
            "training's, else the predictions are off (retrain to embed them)",
            stacklevel=3,
        )
        return (prep if prep is not None else load_prep_config()), given
    try:
        ckpt_prep = prep_config_from_resolved(trained, f"--ckpt {path}: VINetDataModule prep")
    except ConfigError as exc:
        raise UserError(f"{exc} (a checkpoint of another version of vinet_lightning?)") from None
    if prep is not None:
        diff = settings_diff(trained, prep.resolved(), skip=RUN_TIME_EXEMPT)
        if diff:
            mine = prep.resolved()
            what = "; ".join(
                f"{k}: trained {setting_at(trained, k)!r}, --prep {setting_at(mine, k)!r}"
                for k in diff
            )
            raise UserError(
                f"--ckpt {path} was trained with other preprocessing than --prep gives ({what}); "
                "leave --prep out: the checkpoint's own settings are used"
            )
    return ckpt_prep, "checkpoint"


class VINetPredictor:
    """A :class:`~vinet_lightning.nav.predictors.Predictor` backed by a VINet checkpoint.

    Needs live sensors (``wants_sensors``; the tracking driver passes them on). ``records`` keeps,
    per prediction, the frame time, the class and the scores, and with ``keep_inputs`` the raw
    sample (patch, IMU window) and the network's normalised inputs; ``skipped`` counts frames
    without a sample by reason (standing still, patch outside the image, window before the start).
    """

    wants_sensors = True

    def __init__(
        self,
        ckpt: str | Path,
        controllers: Sequence[str],
        prep=None,
        keep_inputs: bool = False,
        checkpoint=None,
        threads: int | None = 1,
    ) -> None:
        import torch

        self.ckpt = Path(ckpt)
        loaded = checkpoint if checkpoint is not None else load_vinet_checkpoint(self.ckpt)
        self.module, self.class_names, mean, std, self.channels, *rest = loaded
        missing = [c for c in self.class_names if c not in controllers]
        if missing:
            raise UserError(
                f"--ckpt {self.ckpt}: its classes {', '.join(self.class_names)} include "
                f"{', '.join(missing)}, which has no controller (have {', '.join(controllers)}); "
                "use a cls5 checkpoint (classes = the known terrains) or fit those controllers"
            )
        # run time: the training's settings (pairing: same_time, see run_time_sample)
        self.trained_prep: dict | None = rest[0] if rest else None
        self.prep, self.prep_source = _resolve_prep(self.ckpt, self.trained_prep, prep)
        net = self.module.net_config
        if self.prep.window != net.window or self.prep.patch.size_px != net.patch_size:
            raise UserError(
                f"--ckpt {self.ckpt}: network window {net.window} / patch {net.patch_size} px, "
                f"preprocessing window {self.prep.window} / patch {self.prep.patch.size_px} px"
            )
        self.spec = self._spec(mean, std)
        note = self.spec.code_note(code_digest())
        if note:
            warn_once(f"--ckpt {self.ckpt}: {note}")
        # the one inference path: the raw-input model (normalisation and patch conversion
        # inside, as in the robot bundle) on the checkpoint's spec
        self.perception = eager_perception(self.spec, self.module.net)
        self.keep_inputs = keep_inputs
        self.threads = threads
        self._torch = torch
        self.live = None
        self.records: list[dict[str, Any]] = []
        self.skipped: Counter[str] = Counter()
        self.infer_s: list[float] = []

    def _spec(self, mean: np.ndarray, std: np.ndarray) -> ModelDescription:
        """The checkpoint's ModelDescription; for an older checkpoint without one (or a loaded
        checkpoint whose preprocessing was replaced), the same spec built from the preprocessing
        resolved above (its own, ``--prep`` or the default)."""
        spec = getattr(self.module, "spec", None)
        if spec is not None and spec.preprocessing == self.trained_prep:
            return spec
        from vinet_lightning.errors import ConfigError

        net = dataclasses.asdict(self.module.net_config)
        prep = self.trained_prep if self.trained_prep is not None else self.prep.resolved()
        dm = {
            "prep": prep,
            "imu_mean": [float(v) for v in mean],
            "imu_std": [float(v) for v in std],
            "imu_channels": self.channels,
        }
        try:
            return describe_model(net, {"class_names": self.class_names}, dm, f"--ckpt {self.ckpt}")
        except ConfigError as exc:
            raise UserError(str(exc)) from None

    # ---- wiring --------------------------------------------------------------------------
    def attach_sensors(self, live) -> None:
        """Start of a run: the sensors, the camera model and IMU mounting from /tf_static."""
        from vinet_lightning.logs.topics import load_topic_map
        from vinet_lightning.runtime.sim_driver import live_camera

        self.cam, r_bi = live_camera(live, load_topic_map(self.prep.topics).base_frame)
        self.r_bi = r_bi if r_bi is not None else np.eye(3)
        self.live = live
        self.cam_dt = 1.0 / live.robot.camera.rate_hz
        self._next_frame = 0
        self.records, self.skipped, self.infer_s = [], Counter(), []

    # ---- the Predictor call --------------------------------------------------------------
    def __call__(self, t: float, x: float, y: float, yaw: float) -> str | None:
        """A class when a new frame has become usable since the last call, else None."""
        if self.live is None:
            raise RuntimeError("VINetPredictor needs live sensors: drive it in Simulator.run")
        ready = self.live.ready_s()
        if ready < self._next_frame * self.cam_dt - 1e-9:
            return None
        frames = self.live.frames(ready)  # every frame up to `ready`, in order
        if len(frames) <= self._next_frame:
            return None
        self._next_frame = len(frames)
        frame = frames[-1]  # the newest; older unclassified ones are stale
        sample = self.sample_at(frame, ready)
        if sample.reason is not None:
            self.skipped[sample.reason] += 1
            return None
        return self._classify(t, sample, ready)

    def streams(self, until_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """odom (N, 6), imu (N, 7), pwm (N, 3) received up to ``until_s``, as the log reader's
        :class:`~vinet_lightning.logs.streams.Streams` arrays (times in seconds)."""
        from vinet_lightning.logs.streams import yaw_from_quaternions

        live = self.live
        o_ns, o = live.odom(until_s)
        yaw = yaw_from_quaternions(o[:, 2], o[:, 3], o[:, 4], o[:, 5])
        odom = np.column_stack([o_ns * 1e-9, o[:, 0], o[:, 1], yaw, o[:, 6], o[:, 7]])
        i_ns, acc, gyr = live.imu(until_s)
        imu = np.column_stack([i_ns * 1e-9, acc, gyr])
        p_ns, duty = live.pwm(until_s)
        pwm = np.column_stack([p_ns * 1e-9, duty])
        return odom, imu, pwm

    def sample_at(self, frame, until_s: float):
        """The run-time sample of one live frame from the streams up to ``until_s``."""
        from vinet_lightning.preprocess.samples import run_time_sample

        odom, imu, pwm = self.streams(until_s)
        msg = types.SimpleNamespace(format="jpeg", data=frame.jpeg)
        t_f = frame.stamp_ns * 1e-9  # log time base, as the reader gives it
        sample = run_time_sample(
            t_f, msg, IMAGE_TYPE, self.cam, odom, imu, pwm, self.prep, r_bi=self.r_bi
        )
        self._pose_at_frame = [float(np.interp(t_f, odom[:, 0], odom[:, k])) for k in (1, 2, 3)]
        return sample

    def _classify(self, t: float, sample, until_s: float) -> str:
        torch = self._torch
        t0 = time.perf_counter()
        prev = torch.get_num_threads()
        if self.threads and self.threads != prev:
            # one sample inside the control loop: intra-op threads only fight the loop's own
            # (BLAS, solver) threads for the cores; 1 thread measured 100x faster here
            torch.set_num_threads(self.threads)
        try:
            probs = self.perception.predict(sample.patch[None], sample.imu[None])[0]
        finally:
            if torch.get_num_threads() != prev:
                torch.set_num_threads(prev)
        self.infer_s.append(time.perf_counter() - t0)
        cls = self.class_names[int(np.argmax(probs))]
        # t: control time of the prediction (s); until_s: streams used up to this time (s);
        # t_frame: the frame's log time (s, as the reader and the cache index give it)
        rec: dict[str, Any] = {
            "t": t,
            "until_s": until_s,
            "t_frame": sample.t,
            "class": cls,
            "probs": probs,
        }
        x, y, yaw = self._pose_at_frame  # where the patch lies in the world (for evaluation)
        px, py, _ = sample.patch_pose
        rec["centre"] = (
            x + math.cos(yaw) * px - math.sin(yaw) * py,
            y + math.sin(yaw) * px + math.cos(yaw) * py,
        )
        if self.keep_inputs:  # the raw sample, as the robot's model gets it
            rec.update(patch=sample.patch, imu_raw=sample.imu[:, : self.channels])
        self.records.append(rec)
        return cls

    def summary(self, world=None, labels=None) -> dict[str, Any]:
        """Predictions, frames skipped by reason, classes predicted, median inference time, and
        (given the world and a label table) agreement with the navigation class of the terrain
        at each patch's centre."""
        out: dict[str, Any] = {
            "predictions": len(self.records),
            "skipped": dict(self.skipped),
            "classes": dict(Counter(r["class"] for r in self.records)),
            "infer_ms_median": float(np.median(self.infer_s) * 1e3) if self.infer_s else None,
            "prep": self.prep_source,
            "trained_pairing": (self.trained_prep or {}).get("pairing", {}).get("mode"),
        }
        if world is not None and self.records:
            lab = dict(labels or {})
            truth = [lab.get(str(world.terrain_at(*r["centre"])), "") for r in self.records]
            hits = [r["class"] == c for r, c in zip(self.records, truth)]
            out["agreement"] = float(np.mean(hits))
            by: dict[str, Counter] = {}
            for r in self.records:
                by.setdefault(str(world.terrain_at(*r["centre"])), Counter())[r["class"]] += 1
            out["by_terrain"] = {k: dict(v) for k, v in sorted(by.items())}
        return out
