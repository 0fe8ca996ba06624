"""VINetModule: the LightningModule that trains, validates and tests a VINet (or a branch of it)."""

from __future__ import annotations

import math
from dataclasses import asdict, replace
from pathlib import Path
from typing import Any

import lightning.pytorch as pl
import torch

from vinet_lightning.artifacts.checkpoint_dict import CHECKPOINT_KEY, datamodule_state
from vinet_lightning.artifacts.model import describe_model
from vinet_lightning.config import from_dict
from vinet_lightning.errors import ConfigError
from vinet_lightning.lit.checks import (
    check_batch,
    check_checkpoint,
    check_checkpoint_classes,
    check_datamodule,
    check_num_classes,
    data_geometry,
)
from vinet_lightning.lit.losses import LossConfig, vinet_loss
from vinet_lightning.lit.metrics import (
    confusion_update,
    save_confusion_png,
    summarize_confusion,
    test_summary,
)
from vinet_lightning.lit.mlflow_logging import log_artifact, publish_test_artifacts, run_id_of
from vinet_lightning.lit.nav_metrics import nav_test_metrics
from vinet_lightning.models.config import VINetConfig
from vinet_lightning.models.vinet import VINet

__all__ = ["VINetModule"]

CHECKPOINT_FORMAT = 1


def _inputs(batch: dict[str, torch.Tensor]) -> tuple[torch.Tensor, torch.Tensor]:
    """(image, imu) of a batch; a modality the datamodule leaves out becomes an empty tensor
    (the single-branch network never reads it)."""
    empty = torch.empty(0, device=batch["label"].device)
    return batch.get("image", empty), batch.get("imu", empty)


class VINetModule(pl.LightningModule):
    """Training logic around :class:`~vinet_lightning.models.VINet` (paper, Implementation).

    Args:
        net: the network's settings (modality, backbone, dims, ablation switches).
        loss: which loss terms and weights (inter CE, shared-embedding MSE).
        lr: Adam learning rate (paper: 3e-4).
        lr_decay: ExponentialLR factor per epoch (paper: 0.95).
        weight_decay: Adam weight decay (paper: none).

    Metrics (``train/``, ``val/``, ``test/`` prefixes): ``acc`` (eq. 7), ``balanced_acc``,
    ``acc/<class>``; in test also ``acc_terrain/<terrain>`` and, when the test split holds terrains
    that are not classes (``cls5``: unknown terrains with navigation labels), ``acc_unknown`` and
    ``acc_known``. Confusion matrices are written as PNG (and logged to MLflow when the logger is
    MLflow), the test one also as semantic terrain → predicted navigation class.
    """

    def __init__(
        self,
        net: VINetConfig = VINetConfig(),  # noqa: B008 - frozen dataclass, immutable default
        loss: LossConfig = LossConfig(),  # noqa: B008
        lr: float = 3e-4,
        lr_decay: float = 0.95,
        weight_decay: float = 0.0,
    ) -> None:
        super().__init__()
        # load_from_checkpoint passes the saved plain dicts back
        if isinstance(net, dict):
            net = from_dict(VINetConfig, net, "checkpoint hyper_parameters.net")
        if isinstance(loss, dict):
            loss = from_dict(LossConfig, loss, "checkpoint hyper_parameters.loss")
        self.save_hyperparameters(
            {
                "net": asdict(net),
                "loss": asdict(loss),
                "lr": lr,
                "lr_decay": lr_decay,
                "weight_decay": weight_decay,
            }
        )
        self.net_config = net
        self.loss_config = loss
        # None patch size / IMU dims / window (conf/model/vinet.yaml): the data's, known at setup
        self.net: VINet | None = None if net.derived else VINet(net)
        self.class_names = [f"class_{i}" for i in range(net.num_classes or 0)]
        self.terrain_names = list(self.class_names)
        self.catalog: dict[str, Any] | None = None  # the datamodule's terrain catalog (dict)
        self.test_results: dict[str, Any] = {}
        self.val_results: dict[str, Any] = {}
        self._cm: dict[str, torch.Tensor] = {}
        self._batch_checked = False
        #: set by the CLI for ``--ckpt_path``: a network built at setup skips pretrained weights
        self.weights_in_checkpoint = False

    def _forward_batch(self, batch: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
        if not self._batch_checked:  # once: a wrong patch size fails here, not in a matmul
            check_batch(batch, self.net_config)
            self._batch_checked = True
        return self.net.forward_all(*_inputs(batch))

    # ---- data contract -------------------------------------------------------------------
    def setup(self, stage: str) -> None:
        """Check the datamodule against the network (one clear error) and take its names."""
        dm = getattr(self.trainer, "datamodule", None)
        if dm is None:
            return
        if self.net is None:
            self._build_from_data(dm)
        check_datamodule(dm, self.net_config, stage)
        self.class_names = list(dm.class_names)
        self.terrain_names = list(getattr(dm, "terrain_names", self.class_names))
        cat = getattr(dm, "catalog", None)
        self.catalog = cat.to_dict() if hasattr(cat, "to_dict") else cat
        table = getattr(dm, "_table", None)  # its label table: eq. (1) evidence for the regret
        self.nav_evidence = dict(getattr(table, "evidence", None) or {})

    def _build_from_data(self, dm: Any) -> None:
        """Build the network with the datamodule's geometry (its preprocessing's window D and
        patch size, its IMU channels C) and classes (its catalog and split): one value, one
        home; the checkpoint then holds them. A stated number of classes that disagrees is
        ``check_datamodule``'s error (it names the catalog and split)."""
        geometry = data_geometry(dm)
        net = self.net_config
        check_num_classes(dm, net.num_classes)  # before building: it names catalog and split
        if net.num_classes is None and "num_classes" not in geometry:
            raise ConfigError(
                f"data: {type(dm).__name__} has no class names after setup(); model.net."
                "num_classes is null (the data's): give it, or a datamodule that names its classes"
            )
        for key, have in (
            ("patch_size", net.patch_size),
            ("imu_dims", net.imu_dims),
            ("window", net.window),
        ):
            if have is not None and have != geometry[key]:
                raise ConfigError(
                    f"model.net.{key} is {have}, but the data ({type(dm).__name__}) gives "
                    f"{geometry[key]}; leave model.net.{key} out (null): it is the data's"
                )
        self.net_config = net.resolved(**geometry)
        self.hparams["net"] = asdict(self.net_config)
        if self.weights_in_checkpoint:  # `--ckpt_path`: its weights replace any pretrained ones
            from vinet_lightning.models.backbone import weights_from_checkpoint

            with weights_from_checkpoint():
                self.net = VINet(self.net_config)
        else:
            self.net = VINet(self.net_config)

    def forward(self, image: torch.Tensor, imu: torch.Tensor) -> torch.Tensor:
        """Class scores (B, n) of the wrapped network."""
        return self.net(image, imu)

    # ---- steps ---------------------------------------------------------------------------
    def training_step(self, batch: dict[str, torch.Tensor], batch_idx: int) -> torch.Tensor | None:
        """Weighted CE + inter CE + eq. (6) MSE on one batch (a 1-sample batch is skipped:
        BatchNorm cannot train on it; it happens when the split size is 1 modulo the batch)."""
        if batch["label"].shape[0] < 2:
            return None
        out = self._forward_batch(batch)
        terms = vinet_loss(out, batch["label"], self.loss_config)
        n = batch["label"].shape[0]
        for key, value in terms.items():
            self.log(
                f"train/{key}",
                value,
                on_step=False,
                on_epoch=True,
                batch_size=n,
                sync_dist=True,
                prog_bar=key == "loss",
            )
        acc = (out["logits"].argmax(1) == batch["label"]).float().mean()
        self.log("train/acc", acc, on_step=False, on_epoch=True, batch_size=n, sync_dist=True)
        return terms["loss"]

    def _eval_step(self, batch: dict[str, torch.Tensor], stage: str) -> None:
        out = self._forward_batch(batch)
        target = batch["label"]
        loss = vinet_loss(out, target, self.loss_config)["loss"]
        self.log(f"{stage}/loss", loss, on_epoch=True, batch_size=target.shape[0], sync_dist=True)
        pred = out["logits"].argmax(1)
        n = self.net_config.num_classes
        cm = self._cm.setdefault(stage, torch.zeros(n, n, dtype=torch.long, device=self.device))
        confusion_update(cm, pred, target)
        if stage == "test":
            k = len(self.terrain_names)
            sem = self._cm.setdefault(
                "test_semantic", torch.zeros(k, n, dtype=torch.long, device=self.device)
            )
            confusion_update(sem, pred, batch["semantic"], num_cols=n)
            hits = self._cm.setdefault(
                "test_terrain_hits", torch.zeros(k, 2, dtype=torch.long, device=self.device)
            )
            correct = (pred == target).long()
            hits[:, 0].index_add_(0, batch["semantic"], correct)
            hits[:, 1].index_add_(0, batch["semantic"], torch.ones_like(correct))

    def validation_step(self, batch: dict[str, torch.Tensor], batch_idx: int) -> None:
        """Accumulate the validation confusion matrix."""
        self._eval_step(batch, "val")

    def test_step(self, batch: dict[str, torch.Tensor], batch_idx: int) -> None:
        """Accumulate the test confusion matrices (navigation labels in ``cls5``)."""
        self._eval_step(batch, "test")

    def predict_step(self, batch: dict[str, torch.Tensor], batch_idx: int) -> dict[str, Any]:
        """Probabilities, predicted class and cache row of each sample."""
        probs = torch.softmax(self.net(*_inputs(batch)), dim=1)
        return {"probs": probs, "pred": probs.argmax(1), "index": batch.get("index")}

    # ---- epoch ends: metrics and figures ---------------------------------------------------
    def on_validation_epoch_start(self) -> None:
        """Reset the validation confusion matrix."""
        self._cm.pop("val", None)

    def on_test_epoch_start(self) -> None:
        """Reset the test confusion matrices."""
        for key in ("test", "test_semantic", "test_terrain_hits"):
            self._cm.pop(key, None)

    def _reduced(self, key: str) -> torch.Tensor | None:
        cm = self._cm.get(key)
        if cm is None:
            return None
        # DDP: each rank saw its shard of the data; the matrix is the sum over ranks
        return self.trainer.strategy.reduce(cm.clone(), reduce_op="sum").cpu()

    def _log_summary(self, stage: str, cm: torch.Tensor) -> dict[str, Any]:
        s = summarize_confusion(cm)
        self.log(f"{stage}/acc", s["acc"], sync_dist=False)
        self.log(f"{stage}/balanced_acc", s["balanced_acc"], sync_dist=False)
        for name, value in zip(self.class_names, s["per_class"]):
            if not math.isnan(value):
                self.log(f"{stage}/acc/{name}", value, sync_dist=False)
        return s

    def on_validation_epoch_end(self) -> None:
        """Log eq. (7), balanced and per-class accuracy of the epoch."""
        cm = self._reduced("val")
        if cm is None or self.trainer.sanity_checking:
            return
        self.val_results = {**self._log_summary("val", cm), "confusion": cm.tolist()}

    def on_fit_end(self) -> None:
        """Write the last validation confusion matrix as PNG (and to MLflow)."""
        if self.val_results and self.trainer.is_global_zero:
            cm = torch.tensor(self.val_results["confusion"])
            self._publish_figure(
                "val_confusion.png", cm, self.class_names, self.class_names, "val (known terrains)"
            )

    def on_test_epoch_end(self) -> None:
        """Log test metrics, per-terrain accuracy and both confusion matrices."""
        cm = self._reduced("test")
        if cm is None:
            return
        sem = self._reduced("test_semantic")
        hits = self._reduced("test_terrain_hits")
        res = test_summary(cm, sem, hits, self.class_names, self.terrain_names)
        self._log_summary("test", cm)
        evidence = getattr(self, "nav_evidence", {})
        nav = nav_test_metrics(cm, sem, self.class_names, self.terrain_names, evidence)
        for key, value in nav.items():  # majority baseline, regret (lit/nav_metrics.py)
            self.log(f"test/{key}", float(value), sync_dist=False)
        for name, value in res["per_terrain"].items():
            self.log(f"test/acc_terrain/{name}", value, sync_dist=False)
        for key in ("acc_unknown", "acc_known"):
            if key in res:
                self.log(f"test/{key}", res[key], sync_dist=False)
        self.test_results = res
        if self.trainer.is_global_zero:
            publish_test_artifacts(self.logger, self._out_dir(), res, hits)

    def _out_dir(self) -> Path:
        return Path(self.trainer.default_root_dir) / "figures"

    def _publish_figure(self, name: str, cm: torch.Tensor, rows, cols, title: str, **kw) -> None:
        path = save_confusion_png(self._out_dir() / name, cm, rows, cols, title, **kw)
        log_artifact(self.logger, path, "figures")

    # ---- optimisation ----------------------------------------------------------------------
    def configure_optimizers(self) -> dict[str, Any]:
        """Adam (lr 3e-4) with exponential decay 0.95 per epoch, as in the paper."""
        params = [p for p in self.parameters() if p.requires_grad]
        opt = torch.optim.Adam(params, lr=self.hparams.lr, weight_decay=self.hparams.weight_decay)
        sched = torch.optim.lr_scheduler.ExponentialLR(opt, gamma=self.hparams.lr_decay)
        return {"optimizer": opt, "lr_scheduler": {"scheduler": sched, "interval": "epoch"}}

    # ---- checkpoints ---------------------------------------------------------------------
    def on_save_checkpoint(self, checkpoint: dict[str, Any]) -> None:
        """Add the VINet section; a reload never fetches pretrained weights again."""
        section = {
            "format": CHECKPOINT_FORMAT,
            "net": asdict(self.net_config),
            "class_names": self.class_names,
            "terrain_names": self.terrain_names,
            "catalog": self.catalog,
            "mlflow_run_id": run_id_of(self.logger),
        }
        # the ModelDescription, built once here from the network and the datamodule's state
        # (already in the checkpoint; synthetic data: a description flagged synthetic)
        dm = datamodule_state(checkpoint)
        if dm is not None:
            section["spec"] = describe_model(section["net"], section, dm, "checkpoint").to_dict()
        checkpoint[CHECKPOINT_KEY] = section
        hp = checkpoint.get("hyper_parameters")
        if isinstance(hp, dict) and isinstance(hp.get("net"), dict):
            hp["net"] = asdict(replace(self.net_config, pretrained="off"))

    def on_load_checkpoint(self, checkpoint: dict[str, Any]) -> None:
        """Refuse a checkpoint of another model or another network configuration."""
        trainer = self._trainer
        path = str(trainer.ckpt_path) if trainer is not None and trainer.ckpt_path else None
        section = check_checkpoint(checkpoint, self.net_config, path)
        dm = getattr(trainer, "datamodule", None) if trainer is not None else None
        check_checkpoint_classes(section, getattr(dm, "class_names", None), path)
        self.class_names = list(section.get("class_names", self.class_names))
        self.terrain_names = list(section.get("terrain_names", self.class_names))
        self.catalog = section.get("catalog", self.catalog)
