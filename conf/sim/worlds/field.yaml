# A single-terrain field, used for every terrain: load it as `field_<terrain>` (or just the
# terrain's name); the loader fills in `name` and `default`.
description: a large field of one terrain
bounds: [-12.0, 12.0, -12.0, 12.0]
start: [0.0, 0.0, 0.0]
