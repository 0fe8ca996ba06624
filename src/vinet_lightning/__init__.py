"""vinet_lightning: terrain-aware navigation with VINet (Guan et al., ICRA 2023)."""

__version__ = "0.1.0"
