"""Test-only datamodule for the registry tests, importable by class path from the CLI under test."""

from __future__ import annotations

import json
from pathlib import Path

from vinet_lightning.config import conf_path
from vinet_lightning.terrains import load_catalog
from vinet_lightning.testing.synthetic_data import SyntheticDataModule

# a tiny run through the real CLI: the synthetic experiment, 2 epochs, no progress bars
SYNTHETIC = str(conf_path("experiment", "synthetic.yaml"))
QUICK = [
    "--trainer.max_epochs", "2",
    "--trainer.enable_progress_bar", "false",
    "--trainer.enable_model_summary", "false",
    "--data.init_args.n_train", "64",
    "--data.init_args.n_val", "20",
    "--data.init_args.n_test", "20",
]  # fmt: skip
# physical-unit IMU statistics the checkpoint carries (the pyfunc must normalise with them)
MEAN = [0.01, -0.002, 9.8, 0.0, 0.0, 0.01, 0.5, 0.52]
STD = [0.3, 0.2, 0.08, 0.05, 0.05, 0.12, 0.15, 0.16]
# the synthetic test split's two unknown terrains look like classes 0 and 1 (their nav labels)
LABEL_MAP = {"green_carpet": "black_carpet", "rocky_surface": "concrete"}


class PaperSynthetic(SyntheticDataModule):
    """SyntheticDataModule with the paper catalog's names: classes are the 5 known terrains,
    the test split's unknown terrains are green_carpet and rocky_surface, and its state carries
    the catalog, the navigation-label map and non-trivial IMU statistics, as VINetDataModule's
    does (its batches are the normalised windows; MEAN/STD say what raw units they came from)."""

    def __init__(self, **kwargs) -> None:
        kwargs.setdefault("unknown_terrains", 2)
        super().__init__(**kwargs)
        self.catalog = load_catalog("paper")
        self.class_names = list(self.catalog.known)
        self.terrain_names = self.class_names + list(LABEL_MAP)
        self.label_map = dict(LABEL_MAP)
        self.label_table = "paper"
        self.imu_mean, self.imu_std = list(MEAN), list(STD)

    def state_dict(self) -> dict:
        """VINetDataModule's keys that the registry reads."""
        return {
            **super().state_dict(),
            "catalog": self.catalog.to_dict(),
            "label_map": self.label_map,
            "label_table": self.label_table,
            "fingerprint": self.fingerprint,
            "imu_channels": self.imu_channels,
        }


def add_sha256(bundle: Path) -> None:
    """Give each manifest its files' sha256 (as the contract's newer nav fit writes them), for
    bundles fitted before nav fit wrote them."""
    from vinet_lightning.hashing import sha256_file

    for man in bundle.glob("*/manifest.json"):
        meta = json.loads(man.read_text())
        if "sha256" not in meta:
            meta["sha256"] = {f: sha256_file(man.parent / f) for f in meta["files"]}
            man.write_text(json.dumps(meta, indent=2))


def store_state(trained, name: str) -> tuple[int, int, int]:
    """(registered models, versions of ``name``, logged models): what a failed call must leave."""
    c = trained.client()
    exp_ids = [e.experiment_id for e in c.search_experiments()]
    return (
        len(c.search_registered_models()),
        len(c.search_model_versions(f"name = '{name}'")),
        len(c.search_logged_models(experiment_ids=exp_ids)),
    )


def register_twice_at_once(uri: str, run_id: str, name: str) -> list[str]:
    """Two threads call ``register`` for the same run at the same moment; each outcome is
    ``"ok"`` or ``"error: <message>"`` (a UserError), in the order they finished."""
    import threading

    from vinet_lightning.errors import UserError
    from vinet_lightning.registry.register import register
    from vinet_lightning.registry.store import open_store

    results: list[str] = []
    start = threading.Barrier(2)

    def one() -> None:
        start.wait()
        try:
            register(open_store(uri), run_id=run_id, name=name)
            results.append("ok")
        except UserError as exc:
            results.append(f"error: {exc}")

    threads = [threading.Thread(target=one) for _ in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=240)
    return results


def stop_group(proc, timeout_s: float) -> None:
    """Stop a process started with ``start_new_session=True`` and everything it spawned:
    SIGTERM to its group, SIGKILL after ``timeout_s``."""
    import contextlib
    import os
    import signal
    import subprocess

    with contextlib.suppress(ProcessLookupError):
        os.killpg(proc.pid, signal.SIGTERM)
    try:
        proc.wait(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
