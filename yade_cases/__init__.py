"""YADE scenes. Scripts here run inside YADE (``yade -n -x``); :mod:`yade_cases.launcher` starts
them from ordinary Python (tests, benchmarks, study drivers) without importing YADE.

Scenes: ``biaxial.py`` (drained biaxial between rigid walls, 2D discs or disc clumps, and a 3D
variant), ``periodic_biaxial.py`` (the same test in a periodic cell; both on ``biaxial_base.py``)
and ``direct_shear.py`` (split box, 3D clumps or spheres), each a subclass of
:class:`yade_cases.scene.Scene`, the one protocol (preparation -> loading -> history -> guards ->
snapshots -> finish) on YADE's C++ stress controller and time stepper. Modules by concern:
:mod:`~yade_cases.params` (typed parameters, checked before any work; pure),
:mod:`~yade_cases.runfolder` (run folder, lock, resume, signals, summary),
:mod:`~yade_cases.guards` (refusals and limits), :mod:`~yade_cases.measure` (Love-Weber stress,
coordination, overlaps, energy balance), :mod:`~yade_cases.export` (snapshots, written against
:data:`analysis.snapshot.FIELDS`), :mod:`~yade_cases.sample` (templates, seeded clouds, clumps,
the cache of prepared samples). The loading formulas and the peak/critical state are in
:mod:`analysis.loading` and :mod:`analysis.strength`. Study tables are in ``tables/``. Checks:
``binary_collision.py`` (linear contact law against closed forms), ``clump_import.py``
(textClumps templates), ``clump_mass_check.py`` (clump mass and inertia against closed forms),
``stress_check.py`` (Love-Weber from a snapshot against getStress), ``state_roundtrip.py`` (save,
reload, export). Methods: ``docs/methods.md#9-yade-scenes``.
"""
