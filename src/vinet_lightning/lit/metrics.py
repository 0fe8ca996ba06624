"""Classification metrics from a confusion matrix: averaged accuracy (eq. 7), balanced, per class.

Counting is done here once: :func:`confusion_update` on the training loop's tensors,
:func:`confusion_matrix` on numpy arrays (the SVM, the study analyses, BorealTC). The module
imports no torch itself (a tensor is used through its own methods), so the analyses' command line
starts without it."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    import torch

__all__ = [
    "confusion_figure",
    "confusion_matrix",
    "confusion_update",
    "save_confusion_png",
    "summarize_confusion",
    "test_summary",
]


def confusion_update(
    cm: torch.Tensor, preds: torch.Tensor, target: torch.Tensor, num_cols: int | None = None
) -> torch.Tensor:
    """Add a batch to ``cm`` (rows = target, cols = prediction), in place; returns ``cm``.

    ``target`` may index another set than ``preds`` (e.g. semantic terrain → navigation class),
    so the matrix is (rows, cols) with ``num_cols`` columns.
    """
    rows = cm.shape[0]
    cols = num_cols if num_cols is not None else cm.shape[1]
    flat = target.long() * cols + preds.long()
    cm += flat.bincount(minlength=rows * cols).reshape(rows, cols).to(cm)
    return cm


def _numpy(x, dtype) -> np.ndarray:
    """``x`` (a tensor on any device, an array or nested lists) as a numpy array of ``dtype``."""
    return np.asarray(x.cpu() if hasattr(x, "cpu") else x, dtype=dtype)


def confusion_matrix(pred, label, n: int, n_cols: int | None = None) -> np.ndarray:
    """The counts of (``label``, ``pred``) pairs: an ``np.int64`` (n, n) matrix, rows = truth,
    cols = prediction (the numpy twin of :func:`confusion_update`, for whatever is counted off
    the training loop: the SVM, the study analyses, BorealTC).

    ``label`` may index another set than ``pred`` (semantic terrain -> navigation class): then
    the matrix is (n, ``n_cols``). An index outside its range is a ValueError naming it.
    """
    p = np.asarray(pred, dtype=np.int64).ravel()
    t = np.asarray(label, dtype=np.int64).ravel()
    cols = n if n_cols is None else n_cols
    if p.shape != t.shape:
        raise ValueError(f"confusion_matrix: {p.size} predictions for {t.size} labels")
    for name, v, hi in (("prediction", p, cols), ("label", t, n)):
        if v.size and (v.min() < 0 or v.max() >= hi):
            raise ValueError(f"confusion_matrix: a {name} index outside 0..{hi - 1}")
    return np.bincount(t * cols + p, minlength=n * cols).reshape(n, cols).astype(np.int64)


def summarize_confusion(cm: np.ndarray | torch.Tensor) -> dict[str, float | list[float]]:
    """Metrics of a square confusion matrix (rows = truth).

    ``acc``: eq. (7), correct over all samples. ``balanced_acc``: mean recall over the classes
    that occur in the truth (classes absent from a split do not count). ``per_class``: recall of
    each class (NaN when the class does not occur).
    """
    m = _numpy(cm, np.float64)
    total = m.sum()
    support = m.sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        recall = np.where(support > 0, np.diag(m) / support, np.nan)
    present = recall[support > 0]
    return {
        "acc": float(np.trace(m) / total) if total else float("nan"),
        "balanced_acc": float(present.mean()) if present.size else float("nan"),
        "per_class": [float(r) for r in recall],
        "support": [int(s) for s in support],
    }


def confusion_figure(
    cm: np.ndarray | torch.Tensor,
    row_names: Sequence[str],
    col_names: Sequence[str],
    title: str,
    ylabel: str = "true",
    xlabel: str = "predicted",
):
    """A matplotlib figure of ``cm`` with counts and row-normalised shading."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    m = _numpy(cm, np.float64)
    with np.errstate(invalid="ignore", divide="ignore"):
        norm = np.nan_to_num(m / m.sum(axis=1, keepdims=True))
    fig, ax = plt.subplots(figsize=(1.2 + 0.8 * len(col_names), 1.0 + 0.6 * len(row_names)))
    ax.imshow(norm, cmap="Blues", vmin=0.0, vmax=1.0)
    ax.set_xticks(range(len(col_names)), col_names, rotation=45, ha="right")
    ax.set_yticks(range(len(row_names)), row_names)
    for i in range(m.shape[0]):
        for j in range(m.shape[1]):
            ax.text(
                j,
                i,
                f"{int(m[i, j])}",
                ha="center",
                va="center",
                color="white" if norm[i, j] > 0.5 else "black",
                fontsize=8,
            )
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    fig.tight_layout()
    return fig


def save_confusion_png(path: str | Path, *args, **kwargs) -> Path:
    """Render :func:`confusion_figure` to a PNG at ``path``."""
    import matplotlib.pyplot as plt

    fig = confusion_figure(*args, **kwargs)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def test_summary(
    cm: np.ndarray | torch.Tensor,
    semantic_cm: np.ndarray | torch.Tensor,
    hits: np.ndarray | torch.Tensor,
    class_names: Sequence[str],
    terrain_names: Sequence[str],
) -> dict:
    """Everything a test split reports, for VINet and the SVM baseline alike.

    ``cm``: (n, n) target class × predicted class. ``semantic_cm``: (k, n) semantic terrain ×
    predicted class. ``hits``: (k, 2) per terrain, [correct, total] against the target (the
    navigation label in ``cls5``). Adds ``per_terrain`` accuracy and ``acc_unknown``/``acc_known``
    over terrains that are not / are classes.
    """
    res = summarize_confusion(cm)
    h = _numpy(hits, np.int64)
    res["per_terrain"] = {t: float(c / n) for t, (c, n) in zip(terrain_names, h.tolist()) if n}
    groups = {
        "unknown": [i for i, t in enumerate(terrain_names) if t not in class_names],
        "known": [i for i, t in enumerate(terrain_names) if t in class_names],
    }
    for label, rows in groups.items():
        total = int(h[rows, 1].sum()) if rows else 0
        if total:
            res[f"acc_{label}"] = float(h[rows, 0].sum() / total)
    res["confusion"] = np.asarray(cm).tolist()
    res["semantic_confusion"] = np.asarray(semantic_cm).tolist()
    res["class_names"] = list(class_names)
    res["terrain_names"] = list(terrain_names)
    return res
