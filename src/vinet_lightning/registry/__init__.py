"""The model registry: training runs become versions of a registered model with their controllers.

The only package that talks to MLflow's model registry. ``python -m vinet_lightning.registry``
registers (``register``), promotes under a declarative policy (``promote``, aliases such as
``champion``), lists and shows versions; :func:`fetch_version` gives other parts (deploy) a
version's checkpoint and controllers as local files.

The package re-exports nothing: import from the module that defines a name
(``registry.register.register``, ``registry.promote.promote``, ``registry.versions.fetch_version``,
``registry.policy.load_policy``, ``registry.store.open_store``,
``registry.best_trial.register_best_trial``); ``register`` and ``promote`` are also module names
here, and a face binding the functions would hide those modules.
"""
