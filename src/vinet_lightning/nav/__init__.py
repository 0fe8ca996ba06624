"""Experiments over sim + control: fit controllers, eq. (1) navigation labels, closed-loop courses.

The package re-exports nothing: import from the module that defines a name
(``nav.fit.fit_controllers``, ``nav.fit.load_controllers``, ``nav.label.label_terrains``,
``nav.course.run_course``, ``nav.driver.TrackingDriver``), so that ``import vinet_lightning.nav``
and the CLI's ``--help`` load none of them.
"""
