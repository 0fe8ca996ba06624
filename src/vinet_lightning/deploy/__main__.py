"""``python -m vinet_lightning.deploy [build] --model vinet@champion`` / ``verify BUNDLE`` / ``keygen``.

Builds the robot bundle for the Jetson Orin from the model picked in the registry: the perception
model on raw inputs (uint8 patches + IMU windows in physical units) in TorchScript (and, on
``--formats``, ONNX, torch.export .pt2, a TensorRT engine where there is a GPU), each checked
against eager PyTorch on real samples of the run's logs at batch 8 and 1; the controller of every
navigation class as the robot reads it (GP safe-format parameters, NMPC ``Function.save`` +
settings; the solver compiled to a shared library), each checked; a manifest with every setting
the robot needs; SHA256SUMS over the canonical manifest and every file, optionally signed
(Ed25519, ``--sign KEY``); a tar.gz of it all. ``verify`` re-checks a bundle on the target (a
tarball in a fresh temporary folder); ``keygen`` makes a signing key.
"""

from __future__ import annotations

import sys

from vinet_lightning.cli import user_errors_exit
from vinet_lightning.deploy.arguments import build_parser, with_default_command
from vinet_lightning.deploy.commands import run

__all__ = ["main"]


@user_errors_exit
def main(argv: list[str] | None = None) -> int:
    """Entry point; ``build`` is implied when the first argument is an option."""
    argv = with_default_command(list(sys.argv[1:] if argv is None else argv))
    return run(build_parser(__doc__).parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
