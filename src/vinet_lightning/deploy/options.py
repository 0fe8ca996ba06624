"""What ``python -m vinet_lightning.deploy build`` was asked, as one object the build passes on."""

from __future__ import annotations

from dataclasses import dataclass, field

from vinet_lightning.deploy.parity import PARITY_SAMPLES

__all__ = ["BuildOptions"]


@dataclass
class BuildOptions:
    """What ``python -m vinet_lightning.deploy build`` was asked (see its ``--help``)."""

    model: str | None = None  # NAME@ALIAS or NAME/VERSION in the registry
    version: str | None = None  # with ``name``: a version number
    name: str = "vinet"
    ckpt: str | None = None
    controllers: str | None = None
    out: str = "dist"
    device: str = "cpu"
    half: bool = False
    formats: tuple[str, ...] = ("torchscript",)  # the user's format; others on request
    data: list[str] | None = None  # logs for the parity samples (default: the run's config)
    config: str | None = None  # the run's resolved config (default: from the registry/run)
    samples: int = PARITY_SAMPLES
    fallback: str | None = None  # the scheduler's conservative controller
    tracking_uri: str | None = None
    force: bool = False
    sign: str | None = None  # Ed25519 private key (deploy keygen): writes SHA256SUMS.sig
    gp_torchscript: bool = False  # also ship gp.pt (the runtime reads gp.json + gp.npz)
    aoti: bool = False  # pt2: also an AOTInductor package for this machine (minutes to compile)
    gp_variance: str = "none"  # none | float32 | lowrank (the controller uses the mean only)
    gp_rank: int = 128  # rank of the low-rank variance
    compile_nmpc: bool = True  # casadi-generated C solver as a shared library beside the portable
    cc: str | None = None  # C compiler of the target (default $CC, else cc)
    notes: list[str] = field(default_factory=list)
