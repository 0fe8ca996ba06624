"""Study analyses (issue 18 and after): paired intervals and the verdicts they carry, the coupling
study's gain, fusion, frozen-feature variant, probe and diagnoses, the catalog-s1 diagnosis, the
modality reliance and pairing skew of a checkpoint, the simulated IMU's bands and the trained
baselines; each a module with ``add_arguments(parser)`` and ``run(args)``, run by
``python -m vinet_lightning.sweep.analysis NAME``."""
