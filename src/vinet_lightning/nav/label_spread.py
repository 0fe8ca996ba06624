"""How firm the eq. (1) labels of a catalog are (issue 18, the catalog-s1 diagnosis's part 2):
the label tool rerun in the simulator with the shipped controllers, with a second simulator seed
(the run-to-run spread that more seeds per reference would average), and with controllers
refitted from other excitation seeds (the spread of the fit itself).

This is a navigation experiment (nav fit + nav label), so it lives in nav/, above the study
analyses; ``python -m vinet_lightning.sweep.analysis s1-diagnosis --reuse-sim FILE`` reads what
it writes:

    python -m vinet_lightning.nav.label_spread --out bench/results/s1_label_spread.json
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from collections.abc import Sequence

from vinet_lightning.cli import user_errors_exit
from vinet_lightning.control.settings import load_reference_specs
from vinet_lightning.nav.fit import fit_controllers, load_controllers
from vinet_lightning.nav.label import label_terrains
from vinet_lightning.provenance import write_result
from vinet_lightning.terrains import TerrainCatalog, load_catalog

__all__ = ["label_spread", "main"]


def _as_dict(res) -> dict:
    """A LabelResult as JSON: evidence, per-reference RMSEs and faulty steps."""
    return {
        "evidence": {
            t: {c: e.as_dict() for c, e in per.items()} for t, per in res.evidence.items()
        },
        "per_reference": {
            t: {
                c: {
                    r: {"overall": round(e.overall, 6), "samples": e.samples} for r, e in by.items()
                }
                for c, by in per.items()
            }
            for t, per in res.per_reference.items()
        },
        "faulty_steps": res.faults,
    }


def label_spread(
    controllers: str, cat: TerrainCatalog, fit_seeds: Sequence[int], fit_duration: float
) -> dict:
    """eq. (1) rerun: the ``controllers`` folder's bundles (sim seed 0 on known + unknown, seed 1
    on unknown), and controllers refitted from each excitation seed in ``fit_seeds`` (sim seed
    0, all), each fit ``fit_duration`` s long."""
    specs = load_reference_specs()
    out: dict = {"references": list(specs)}
    ctls = load_controllers(controllers)
    t0 = time.time()
    res = label_terrains(ctls, specs, list(cat.known) + list(cat.unknown), (0,), catalog=cat)
    out["shipped"] = {**_as_dict(res), "wall_s": round(time.time() - t0, 1)}
    print(f"shipped controllers, sim seed 0: {time.time() - t0:.0f} s", flush=True)
    t0 = time.time()
    res = label_terrains(ctls, specs, list(cat.unknown), (1,), catalog=cat)
    out["shipped_seed1"] = {**_as_dict(res), "wall_s": round(time.time() - t0, 1)}
    print(f"shipped controllers, sim seed 1: {time.time() - t0:.0f} s", flush=True)
    for s in fit_seeds:
        with tempfile.TemporaryDirectory(prefix="s1_refit_") as tmp:
            t0 = time.time()
            refit = fit_controllers(tmp, catalog=cat, seed=s, duration_s=fit_duration)
            fit_s = time.time() - t0
            res = label_terrains(
                refit, specs, list(cat.known) + list(cat.unknown), (0,), catalog=cat
            )
        out[f"refit_seed{s}"] = {
            **_as_dict(res),
            "fit_s": round(fit_s, 1),
            "wall_s": round(time.time() - t0, 1),
        }
        print(f"refit excitation seed {s}: {time.time() - t0:.0f} s", flush=True)
    return out


@user_errors_exit
def main(argv: list[str] | None = None) -> int:
    """Write ``{"simulator": label_spread(...)}`` with provenance to ``--out``."""
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--out", default="bench/results/s1_label_spread.json")
    p.add_argument("--catalog", default="sampled_s1", help="conf/terrains/<name>.yaml")
    p.add_argument("--controllers", default="out/sampled_s1/controllers")
    p.add_argument(
        "--fit-seeds",
        nargs="*",
        type=int,
        default=[1, 2],
        help="excitation seeds of the refitted controllers (nav fit --seed)",
    )
    p.add_argument("--fit-duration", type=float, default=80.0, help="nav fit's default 80 s")
    args = p.parse_args(argv)
    cat = load_catalog(args.catalog)
    sim = label_spread(args.controllers, cat, args.fit_seeds, args.fit_duration)
    write_result(
        args.out, {"simulator": sim}, args=args, data=[f"{args.controllers}/controllers.json"]
    )
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
