"""Fixtures for tests, benchmarks and smoke runs: synthetic ROS 2 logs and an in-memory datamodule.

No module of the package imports this one (an import-linter contract in pyproject.toml forbids
it); tests, ``bench/`` and ``conf/experiment/synthetic.yaml`` do.
"""
