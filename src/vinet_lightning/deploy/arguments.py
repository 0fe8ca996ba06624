"""The command line of ``python -m vinet_lightning.deploy``: ``build`` (the default), ``verify``,
``keygen``; :func:`build_parser` is the one parser (the CLI and the docs' command check use it)."""

from __future__ import annotations

import argparse

__all__ = ["EPILOG", "build_parser", "with_default_command"]

EPILOG = """examples:
  python -m vinet_lightning.deploy --model vinet@champion                 # -> dist/vinet-vN/
  python -m vinet_lightning.deploy --model vinet@champion --formats torchscript onnx pt2
  python -m vinet_lightning.deploy --version 3 --name vinet --half --device cuda
  python -m vinet_lightning.deploy --ckpt runs/cls5/checkpoints/best.ckpt \\
      --controllers out/controllers --data out/sim_default --config config_fit.yaml
  python -m vinet_lightning.deploy verify dist/vinet-v1                   # on the robot
  python -m vinet_lightning.deploy keygen keys/deploy.key                 # + keys/deploy.key.pub
  python -m vinet_lightning.deploy --model vinet@champion --sign keys/deploy.key
  python -m vinet_lightning.deploy verify dist/vinet-v1.tar.gz --key keys/deploy.key.pub
"""


def build_parser(description: str | None = None) -> argparse.ArgumentParser:
    """The parser of ``python -m vinet_lightning.deploy`` (its module docstring as description)."""
    ap = argparse.ArgumentParser(
        prog="python -m vinet_lightning.deploy",
        description=description,
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    sub = ap.add_subparsers(dest="cmd", metavar="{build,verify,keygen}")
    b = sub.add_parser(
        "build",
        help="build the robot bundle (the default command)",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    src = b.add_argument_group("which model")
    src.add_argument("--model", help="registered version: NAME@ALIAS (vinet@champion) or NAME/N")
    src.add_argument("--version", help="version number of --name")
    src.add_argument("--name", default="vinet", help="registered model name (with --version)")
    src.add_argument("--ckpt", help="a checkpoint file instead of a registered version")
    src.add_argument(
        "--controllers", help="controller folder (nav fit --out); default: the version's own"
    )
    src.add_argument(
        "--tracking-uri",
        help="MLflow store (default $MLFLOW_TRACKING_URI, else sqlite:///registry/mlflow.db)",
    )
    b.add_argument("--out", default="dist", help="where the bundle folder and .tar.gz go")
    b.add_argument("--device", default="cpu", help="cpu or cuda: where the exported model runs")
    b.add_argument("--half", action="store_true", help="fp16 weights (parity is reported)")
    b.add_argument(
        "--formats",
        nargs="+",
        default=["torchscript"],
        choices=["torchscript", "pt2", "onnx", "tensorrt"],
        help="formats to build (TorchScript always, the runtime's default backend; "
        "onnx for --backend onnxruntime, pt2 for --backend pt2; tensorrt: an FP16 "
        "engine from the ONNX, only where CUDA and the tensorrt package are present, "
        "else an error)",
    )
    b.add_argument(
        "--aoti",
        action="store_true",
        help="with --formats ... pt2: also compile an "
        "AOTInductor package (model.aoti.pt2; needs g++; machine code for this CPU and "
        "torch, so build it on the robot; the runtime's pt2 backend prefers it where "
        "it loads; 12 min for Lite0 on the 2-core build host)",
    )
    b.add_argument(
        "--data",
        nargs="+",
        help="logs for the parity samples (default: the training run's data.init_args.sources)",
    )
    b.add_argument(
        "--config",
        help="the run's resolved config (config_fit.yaml) if the registry/run does not have it",
    )
    b.add_argument(
        "--samples",
        type=int,
        default=8,
        help="validation samples for parity (8: batch 8 and its first at batch 1)",
    )
    b.add_argument(
        "--fallback",
        help="the scheduler's conservative controller (default "
        "conf/control/scheduler.yaml's when the model has it)",
    )
    b.add_argument("--force", action="store_true", help="replace an existing bundle")
    b.add_argument(
        "--sign",
        metavar="KEY",
        help="Ed25519 private key (deploy keygen): sign SHA256SUMS into SHA256SUMS.sig",
    )
    ctl = b.add_argument_group("controllers")
    ctl.add_argument(
        "--gp-torchscript",
        action="store_true",
        help="also ship each GP as TorchScript (gp.pt) for a libtorch consumer; the "
        "runtime reads gp.json + gp.npz",
    )
    ctl.add_argument(
        "--gp-variance",
        default="none",
        choices=["none", "float32", "lowrank"],
        help="with --gp-torchscript: what gp.pt holds besides the float32 mean: "
        "nothing (the controller uses the mean), the exact variance in float32 (n x n per side), or a "
        "low-rank one (--gp-rank); its tolerance goes into the manifest",
    )
    ctl.add_argument("--gp-rank", type=int, default=128, help="rank of --gp-variance lowrank")
    ctl.add_argument(
        "--no-compile-nmpc",
        dest="compile_nmpc",
        action="store_false",
        help="ship only the portable NMPC (Function.save), no compiled solver",
    )
    ctl.add_argument(
        "--cc",
        help="the target's C compiler for the NMPC solver (default $CC, "
        "else cc); e.g. aarch64-linux-gnu-gcc for the Orin",
    )
    v = sub.add_parser(
        "verify",
        help="check a bundle: checksums, signature, schema, pickle, "
        "torch, parity of every format and controller",
    )
    v.add_argument("bundle", help="bundle folder or .tar.gz (unpacked into a fresh temp folder)")
    v.add_argument(
        "--key",
        metavar="PUB",
        help="require a valid signature by this Ed25519 public key (deploy keygen's KEY.pub)",
    )
    v.add_argument(
        "--allow-unchecked",
        nargs="+",
        default=[],
        metavar="FORMAT",
        help="accept these formats although they cannot be run here (e.g. tensorrt "
        "on a machine without a GPU); otherwise such a format fails",
    )
    k = sub.add_parser("keygen", help="write an Ed25519 signing key pair (KEY, KEY.pub)")
    k.add_argument("key", help="private key file to write (mode 0600); KEY.pub beside it")
    k.add_argument("--force", action="store_true", help="replace existing key files")
    return ap


def with_default_command(argv: list[str]) -> list[str]:
    """``build`` is implied when the first argument is an option (not -h/--help)."""
    if not argv or (argv[0].startswith("-") and argv[0] not in ("-h", "--help")):
        return ["build", *argv]
    return argv
