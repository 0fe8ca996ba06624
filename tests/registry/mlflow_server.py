"""`mlflow server` on a free loopback port for tests (the UI, a team's tracking server)."""

from __future__ import annotations

import contextlib
import os
import socket
import subprocess
import sys
import time
import urllib.request
from collections.abc import Iterator
from pathlib import Path

from registry_helpers import stop_group

__all__ = ["free_port", "mlflow_server"]


def free_port() -> int:
    """A TCP port free on 127.0.0.1 right now."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@contextlib.contextmanager
def mlflow_server(
    backend_uri: str, log: Path, artifacts: Path | None = None, timeout_s: float = 120.0
) -> Iterator[str]:
    """Serve ``backend_uri`` on 127.0.0.1 (one worker); yield ``http://127.0.0.1:PORT``; stop
    its whole process group (the server spawns workers)."""
    port = free_port()
    mlflow = str(Path(sys.executable).with_name("mlflow"))
    cmd = [
        mlflow,
        "server",
        "--backend-store-uri",
        backend_uri,
        "--host",
        "127.0.0.1",
        "--port",
        str(port),
        "--workers",
        "1",
    ]
    if artifacts is not None:
        cmd += ["--artifacts-destination", artifacts.as_uri()]
    fh = open(log, "w")
    proc = subprocess.Popen(
        cmd,
        stdout=fh,
        stderr=subprocess.STDOUT,
        start_new_session=True,
        env={**os.environ, "PYTHONWARNINGS": "ignore"},
    )
    url = f"http://127.0.0.1:{port}"
    try:
        t0 = time.monotonic()
        while True:
            try:
                with urllib.request.urlopen(f"{url}/health", timeout=2) as r:
                    if r.status == 200:
                        break
            except OSError:
                pass
            if proc.poll() is not None or time.monotonic() - t0 > timeout_s:
                raise RuntimeError(
                    f"mlflow server did not come up ({log}):\n" + log.read_text()[-3000:]
                )
            time.sleep(0.5)
        yield url
    finally:
        stop_group(proc, 20)
        fh.close()
