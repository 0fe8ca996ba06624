"""The MLflow UI as a person uses it: headless Chromium on `mlflow server` (loopback) finds the
registered model, its version with the champion alias, and the version's controller artifacts."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from headless_browser import find_chromium, headless_chromium
from mlflow_server import mlflow_server

from vinet_lightning.registry.__main__ import main

KNOWN = ["black_carpet", "concrete", "grass", "soil", "mulch"]
CHROMIUM = find_chromium()


@pytest.mark.skipif(CHROMIUM is None, reason="no chromium on PATH (apt-get install chromium)")
def test_ui_shows_version_alias_and_controllers(trained, tmp_path, capsys):
    name = "vinet_ui"
    cli = ["--tracking-uri", trained.uri]
    main(
        [
            *cli,
            "register",
            "--run",
            trained.run_id,
            "--controllers",
            str(trained.controllers),
            "--name",
            name,
        ]
    )
    policy = tmp_path / "policy.yaml"
    policy.write_text("champion:\n  controllers_required: true\n")
    main([*cli, "promote", name, "1", "--alias", "champion", "--policy", str(policy)])
    from vinet_lightning.registry.store import open_store
    from vinet_lightning.registry.versions import get_version, ui_paths

    store = open_store(trained.uri)
    paths = ui_paths(store, get_version(store, name, "1"))
    shots = Path(os.environ.get("VINET_SCREENSHOT_DIR") or tmp_path)

    with (
        mlflow_server(trained.uri, tmp_path / "server.log") as url,
        headless_chromium(CHROMIUM) as page,
    ):
        # the registered models page (the URL `make mlflow-ui` prints), then the model's page
        page.goto(f"{url}/#/models")
        page.wait_text("Registered Models", name)
        page.goto(f"{url}/{paths['model']}")
        text = page.wait_text("Version 1", "champion", "controllers")
        assert ",".join(KNOWN) in text  # the version's controllers tag
        model_png = page.screenshot(shots / "registry_ui_model.png")
        # the version: alias, source run, its description naming the controllers
        page.goto(f"{url}/{paths['version']}")
        page.wait_text("Version 1", "champion", "Source Run", "controllers")
        # the version's artifacts (its logged model): open artifacts/ then controllers/
        page.goto(f"{url}/{paths['artifacts']}")
        page.wait_text("MLmodel", "artifacts")
        page.click_text("artifacts")
        page.wait_text("model.ckpt", "controllers", "vinet.json", "spec.json")
        page.click_text("controllers")
        page.wait_text("controllers.json", *KNOWN)
        page.click_text("grass")
        page.wait_text("manifest.json", "nmpc.casadi", "gp.json")
        artifacts_png = page.screenshot(shots / "registry_ui_controllers.png")
    with capsys.disabled():
        print(f"\nUI screenshots: {model_png} {artifacts_png}")
    assert model_png.stat().st_size > 10_000 and artifacts_png.stat().st_size > 10_000
