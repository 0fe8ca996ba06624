"""The team setup: a training run logged to `mlflow server --backend-store-uri postgresql://…`,
then the same registry commands against that server's URL, and the pyfunc loaded from it."""

from __future__ import annotations

import numpy as np
import pytest
from mlflow_server import mlflow_server
from registry_helpers import QUICK, SYNTHETIC, register_twice_at_once

from vinet_lightning.registry.__main__ import main

KNOWN = ["black_carpet", "concrete", "grass", "soil", "mulch"]


@pytest.mark.postgres
@pytest.mark.slow  # ~50 s: a server start, a training and a registration over HTTP
def test_register_promote_load_through_a_postgres_backed_server(
    postgres_url, trained, tmp_path, capsys, monkeypatch
):
    import mlflow

    from vinet_lightning.__main__ import main as train

    monkeypatch.chdir(tmp_path)
    with mlflow_server(postgres_url, tmp_path / "server.log", tmp_path / "artifacts") as url:
        monkeypatch.setenv("MLFLOW_TRACKING_URI", url)  # as a team member sets it
        train(
            [
                "fit",
                "--config",
                SYNTHETIC,
                *QUICK,
                "--trainer.max_epochs",
                "1",
                "--data.class_path",
                "registry_helpers.PaperSynthetic",
                "--trainer.default_root_dir",
                str(tmp_path / "runs"),
            ]
        )
        client = mlflow.MlflowClient(tracking_uri=url, registry_uri=url)
        (run,) = client.search_runs([client.get_experiment_by_name("synthetic").experiment_id])
        main(["register", "--run", run.info.run_id, "--controllers", str(trained.controllers)])
        policy = tmp_path / "policy.yaml"
        policy.write_text("champion:\n  controllers_required: true\n"
                          "  metrics_min: {val/acc: 0.0}\n")  # fmt: skip
        main(["promote", "vinet", "1", "--alias", "champion", "--policy", str(policy)])
        capsys.readouterr()
        main(["list"])
        out = capsys.readouterr().out
        assert f"in {url}" in out and "champion" in out and "5 (black_carpet," in out
        main(["show", "vinet@champion"])
        out = capsys.readouterr().out
        assert "mlflow-artifacts:" in out and all(f"    {t}" in out for t in KNOWN)

        mlflow.set_tracking_uri(url)
        mlflow.set_registry_uri(url)
        model = mlflow.pyfunc.load_model("models:/vinet@champion")
        batch = {
            "image": np.full((2, 3, 32, 32), 128, np.uint8),
            "imu": np.zeros((2, 60, 8), np.float32),
        }
        pred = model.predict(batch)
        assert set(pred["class"]) <= set(KNOWN) and len(pred) == 2
        # the store's rows are in PostgreSQL: a second client sees the alias
        from vinet_lightning.registry.versions import fetch_version

        got = fetch_version("vinet@champion", tmp_path / "fetched", tracking_uri=url)
        assert got.aliases == ["champion"] and got.controllers is not None
        _two_at_once(url, run.info.run_id, client)


def _two_at_once(url: str, run_id: str, client) -> None:
    """Two concurrent registrations of one run on a server (no lock file there): one version
    stays, the other call is one clear error (a duplicate found before or after creating)."""
    results = register_twice_at_once(url, run_id, "t_server_concurrent")
    assert sorted(r[:6] for r in results) == ["error:", "ok"], results
    versions = client.search_model_versions("name = 't_server_concurrent'")
    assert len(versions) == 1, [v.version for v in versions]
