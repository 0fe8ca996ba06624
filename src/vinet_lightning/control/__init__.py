"""Per-terrain GP + NMPC trajectory tracking, references, tracking error and the scheduler.

casadi loads only when an NMPC is built (``control/nmpc.py`` imports it there), so importing the
package stays cheap.
"""

from __future__ import annotations

from vinet_lightning.artifacts.nmpc_settings import NMPCSettings
from vinet_lightning.control.gp import GaussianProcess
from vinet_lightning.control.nmpc import NMPC
from vinet_lightning.control.reference import Reference, make_reference
from vinet_lightning.control.scheduler import Scheduler, SchedulerSettings
from vinet_lightning.control.terrain_gp import TerrainGP
from vinet_lightning.control.tracking import TrackingError, tracking_error

__all__ = [
    "NMPC",
    "GaussianProcess",
    "NMPCSettings",
    "Reference",
    "Scheduler",
    "SchedulerSettings",
    "TerrainGP",
    "TrackingError",
    "make_reference",
    "tracking_error",
]
