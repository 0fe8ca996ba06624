"""The terrain names every part shares (the paper's benchmark); one definition, imported by all.

``KNOWN_TERRAINS`` are the paper's navigation classes p0..p4, in this order; the
``UNKNOWN_TERRAINS`` are tested against their navigation labels (eq. 1); together they are the
11 perception terrains. Artificial grass is driven on (the paper's course) but never classified.
The physical and visual parameters of each live in ``conf/sim/terrains.yaml``.
"""

from __future__ import annotations

__all__ = ["KNOWN_TERRAINS", "NAV_ONLY_TERRAINS", "PERCEPTION_TERRAINS", "UNKNOWN_TERRAINS"]

KNOWN_TERRAINS = ("black_carpet", "concrete", "grass", "soil", "mulch")
UNKNOWN_TERRAINS = (
    "green_carpet",
    "rocky_surface",
    "wood_rocks",
    "asphalt",
    "small_rocks",
    "smooth_tiles",
)
PERCEPTION_TERRAINS = KNOWN_TERRAINS + UNKNOWN_TERRAINS
NAV_ONLY_TERRAINS = ("artificial_grass",)
