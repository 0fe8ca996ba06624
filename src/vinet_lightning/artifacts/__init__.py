"""What a model carries to the robot, typed, each with one reader and one writer: the model
description (preprocessing, classes, normalisation, calibration), the controllers record (GP mean,
NMPC settings, cost matrix), the bundle manifest (schema version), layout, integrity and signing.

A low floor: it imports only the base modules (config, errors, hashing, atomic) and third-party
libraries; lit, control, registry, deploy and runtime import it, never the other way round."""
