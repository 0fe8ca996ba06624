"""Importers: other datasets' layouts → ROS 2 MCAP logs the datamodule reads like any other.

``python -m vinet_lightning.data import FORMAT SRC OUT``; formats: ``borealtc``
(:mod:`.borealtc`).
"""
