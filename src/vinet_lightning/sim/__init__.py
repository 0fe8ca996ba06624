"""The simulated terrain world: terrains, a tracked robot, sensors, drivers and MCAP recording.

The package re-exports nothing, so that ``python -m vinet_lightning.sim --help`` and every importer
of one sim module load only what they use (importing all of them costs about 0.3-0.5 s of numpy
and the simulator's modules; bench/results/cli_startup_house_after.json). Import from the module
that defines a name: ``world`` (``load_world``, ``World``, ``list_worlds``), ``simulator``
(``Simulator``, ``Rollout``, ``rollout``), ``recorder`` (``record``, ``make_driver``, ``TOPICS``),
``drivers`` (``Driver``, ``Command``, ``Odom``, ``NominalInverse``, the built-in drivers,
``reference_path``), ``robot`` (``load_robot``, ``Robot``), ``terrain`` (``load_terrains``),
``terrain_types`` (``Terrain``, ``Visual``, ``Physical``), ``dataset`` (``record_dataset``,
``load_profile``), ``live`` (``LiveSensors``: sensor messages during a run, for a driver with
``wants_sensors``), ``sensors`` (``START_NS``) and ``camera`` (``CameraModel``). The terrain names
of the default catalog are ``vinet_lightning.terrains.default_catalog()``'s lists.
"""
