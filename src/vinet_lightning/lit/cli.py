"""The training CLI: :class:`VINetCLI` (LightningCLI over VINetModule and any datamodule),
:func:`cli` to build and run it, :func:`build_parser` for its parser alone (the sweep driver checks
a spec's keys against it). ``python -m vinet_lightning`` dispatches here."""

from __future__ import annotations

import contextlib
import io
import os
import time
from pathlib import Path
from typing import Any

os.environ.setdefault("JSONARGPARSE_DEPRECATION_WARNINGS", "off")

from lightning.pytorch import LightningDataModule
from lightning.pytorch.cli import LightningCLI

from vinet_lightning.config import conf_path, from_dict
from vinet_lightning.errors import UserError
from vinet_lightning.lit.mlflow_logging import LogConfigToMLflow
from vinet_lightning.lit.module import VINetModule
from vinet_lightning.models.config import VINetConfig

__all__ = [
    "DEFAULT_CONFIGS",
    "VINetCLI",
    "build_parser",
    "build_parser_state",
    "cli",
    "parse_check",
    "run_name_for",
]

_LOGGER_CLASSES = ("VINetMLFlowLogger", "MLFlowLogger")


def _imu_dims(cfg: Any) -> Any:
    """C of a parsed configuration: ``model.net.imu_dims``, else (null: the data's) the data's
    ``imu_channels``."""
    net = cfg.get("model", {}).get("net", {})
    dims = net.get("imu_dims") if hasattr(net, "get") else None
    if dims is None:
        data = cfg.get("data", {})
        init = data.get("init_args", {}) if hasattr(data, "get") else {}
        dims = init.get("imu_channels") if hasattr(init, "get") else None
    return dims if dims is not None else "data"


def run_name_for(net: Any, experiment: str, stage: str, imu_dims: Any = None) -> str:
    """A name a person can find in the MLflow UI, e.g.
    ``cls5-both-efficientnet_b0-imu8-d256-fit-20261212-0930``; ablations add ``-no_<switch>``.
    ``imu_dims``: C when the network leaves it to the data (``model.net.imu_dims: null``)."""
    get = (lambda k, d=None: net.get(k, d)) if hasattr(net, "get") else (lambda k, d=None: d)
    parts = [experiment, str(get("modality", "both"))]
    if get("modality", "both") != "imu":
        parts.append(str(get("backbone", "efficientnet_b0")))
        if get("pretrained", "off") != "off":
            parts.append("pre")
    if get("modality", "both") != "image":
        parts.append(f"imu{get('imu_dims') or imu_dims}")
    parts.append(f"d{get('shared_dim', 256)}")
    if get("denoise", True) is False:
        parts.append("no_denoise")
    if get("learned_weighting", True) is False:
        parts.append("concat")
    parts += [stage, time.strftime("%Y%m%d-%H%M%S")]
    return "-".join(parts)


def _checkpoint_run_id(path: str) -> str | None:
    import torch

    try:
        ckpt = torch.load(path, map_location="cpu", weights_only=True)
    except Exception:  # unreadable here: Lightning reports it properly later
        return None
    section = ckpt.get("vinet") if isinstance(ckpt, dict) else None
    return section.get("mlflow_run_id") if isinstance(section, dict) else None


class VINetCLI(LightningCLI):
    """LightningCLI over :class:`VINetModule` and any LightningDataModule (``data.class_path``).

    Before instantiation it names the MLflow run and, for ``--ckpt_path`` from an MLflow-logged
    training, continues that run, so ``fit`` and a later ``test`` of its checkpoint share one run.
    """

    #: replaces modality/backbone in run names (e.g. ``svm_pca`` for the SVM baseline)
    model_label: str | None = None

    def _parse_ckpt_path(self) -> None:
        """Check ``--ckpt_path`` against the configuration instead of overriding it.

        Lightning's CLI replaces the model's settings with the checkpoint's hyper-parameters, so
        ``--model.net.shared_dim 64`` with a d = 32 checkpoint would silently run d = 32. Here the
        configuration stays what the user wrote, and a checkpoint that is not a VINet checkpoint,
        or whose network differs from it, is one UserError before anything is built. The
        pretrained weights are not read again (see ``instantiate_classes``): the checkpoint holds
        the trained ones.
        """
        from vinet_lightning.artifacts.checkpoint_dict import read_checkpoint_dict
        from vinet_lightning.lit.checks import check_checkpoint

        sub = self.config.get("subcommand")
        if not sub:
            return
        ckpt_path = self.config[sub].get("ckpt_path")
        if not ckpt_path or ckpt_path in ("last", "best", "hpc", "registry"):
            return
        if not Path(ckpt_path).is_file():
            raise UserError(f"--ckpt_path {ckpt_path}: no such checkpoint file")
        # weights only: a crafted checkpoint is refused here, before anything is built or run
        ckpt = read_checkpoint_dict(ckpt_path, "--ckpt_path")
        net_ns = self.config[sub]["model"]["net"]
        net = net_ns.as_dict() if hasattr(net_ns, "as_dict") else dict(net_ns)
        check_checkpoint(ckpt, from_dict(VINetConfig, net, "model.net"), str(ckpt_path))
        self._weights_in_checkpoint = True

    def _prepare_subcommand_kwargs(self, subcommand: str) -> dict[str, Any]:
        """The trainer call's arguments; Lightning reads ``ckpt_path`` weights only (its own
        default is a full unpickle) unless ``--weights_only false`` is given."""
        kwargs = super()._prepare_subcommand_kwargs(subcommand)
        if kwargs.get("ckpt_path") and kwargs.get("weights_only") is None:
            if "weights_only" in self._subcommand_method_arguments.get(subcommand, ()):
                kwargs["weights_only"] = True
        return kwargs

    def instantiate_classes(self) -> None:
        """Instantiate; with a VINet ``--ckpt_path``, without reading pretrained weights."""
        if getattr(self, "_weights_in_checkpoint", False):
            from vinet_lightning.models.backbone import weights_from_checkpoint

            with weights_from_checkpoint():
                super().instantiate_classes()
            if hasattr(self.model, "weights_in_checkpoint"):  # a network built at setup too
                self.model.weights_in_checkpoint = True
        else:
            super().instantiate_classes()

    def before_instantiate_classes(self) -> None:
        """Fill the logger's run name / run id from the configuration and checkpoint."""
        cfg = self.config[self.subcommand] if self.subcommand else self.config
        logger = cfg.get("trainer", {}).get("logger")
        if logger is None or not hasattr(logger, "class_path"):
            return
        if not str(logger.class_path).endswith(_LOGGER_CLASSES):
            return
        init = logger.init_args
        ckpt = cfg.get("ckpt_path")
        if ckpt and not init.get("run_id") and Path(str(ckpt)).is_file():
            run_id = _checkpoint_run_id(str(ckpt))
            if run_id:
                init["run_id"] = run_id
                return
        if not init.get("run_name"):
            net = cfg.get("model", {}).get("net", {})
            experiment = str(init.get("experiment_name", "vinet"))
            stage = self.subcommand or "run"
            if self.model_label:
                imu = _imu_dims(cfg)
                init["run_name"] = "-".join(
                    [experiment, self.model_label, f"imu{imu}", time.strftime("%Y%m%d-%H%M%S")]
                )
            else:
                init["run_name"] = run_name_for(net, experiment, stage, _imu_dims(cfg))


#: loaded before any --config, so conf/ holds every default and experiments only what differs
DEFAULT_CONFIGS = (("trainer", "default.yaml"), ("model", "vinet.yaml"))


def cli(
    args: list[str] | None = None, run: bool = True, cli_class: type[VINetCLI] | None = None
) -> VINetCLI:
    """Build (and by default run) the CLI on ``args`` (``sys.argv[1:]`` when None)."""
    cli_class = cli_class or VINetCLI
    defaults = [str(conf_path(*parts)) for parts in DEFAULT_CONFIGS]
    if run:
        kwargs = {
            c: {"default_config_files": defaults} for c in ("fit", "validate", "test", "predict")
        }
    else:
        kwargs = {"default_config_files": defaults}
    return cli_class(
        VINetModule,
        LightningDataModule,
        subclass_mode_data=True,
        save_config_callback=LogConfigToMLflow,
        save_config_kwargs={"overwrite": True},
        args=args,
        run=run,
        auto_configure_optimizers=False,
        parser_kwargs=kwargs,
    )


class _ParserReady(Exception):
    """Raised by :func:`build_parser`'s CLI subclass once the parser exists (nothing is parsed)."""

    def __init__(self, cli_obj: LightningCLI) -> None:
        super().__init__("parser ready")
        self.cli = cli_obj


def build_parser_state(cli_class: type[VINetCLI] | None = None) -> tuple[Any, dict]:
    """``(parser, subcommand method arguments)`` as LightningCLI's constructor sets them up for
    ``cli_class`` (subcommands fit|validate|test|predict, the conf/ defaults loaded), captured
    before anything is parsed or instantiated. A CLI subclass may adopt them instead of building
    its own (``setup_parser``), as the sweep's pre-forked trial launcher does."""
    base = cli_class or VINetCLI

    class _ParserOnly(base):  # type: ignore[valid-type, misc]
        def parse_arguments(self, parser: Any, args: Any) -> None:
            raise _ParserReady(self)

    try:
        cli([], run=True, cli_class=_ParserOnly)
    except _ParserReady as ready:
        # what LightningCLI.setup_parser sets on the instance (the parser and its subcommands)
        names = ("_subcommand_method_arguments", "_subcommand_parsers")
        state = {n: getattr(ready.cli, n) for n in names if hasattr(ready.cli, n)}
        return ready.cli.parser, state
    raise RuntimeError("LightningCLI did not build a parser")  # pragma: no cover


def build_parser(cli_class: type[VINetCLI] | None = None) -> Any:
    """The CLI's own parser (see :func:`build_parser_state`), nothing parsed or instantiated."""
    return build_parser_state(cli_class)[0]


def parse_check(parser: Any, args: list[str]) -> str | None:
    """Parse ``args`` (``[subcommand, --config ..., --key value ...]``) with ``parser``, as the CLI
    would; return None if they parse, else the parser's error message (nothing is instantiated)."""
    err = io.StringIO()
    try:
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
            parser.parse_args(args)
    except SystemExit:
        lines = [ln.strip() for ln in err.getvalue().splitlines() if ln.strip()]
        first = next((i for i, ln in enumerate(lines) if ln.startswith("error:")), None)
        msg = lines[first:] if first is not None else lines[-3:]
        text = " ".join(msg).removeprefix("error:").strip() or "invalid arguments"
        return text if len(text) < 600 else text[:600] + " …"
    except Exception as exc:  # jsonargparse raises instead of exiting in some versions
        return str(exc).strip() or type(exc).__name__
    return None
