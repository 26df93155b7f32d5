"""YADE scenes. Scripts here run inside YADE (``yade -n -x``); :mod:`yade_cases.launcher` starts
them from ordinary Python (tests, benchmarks) without importing YADE.

Tests: ``biaxial.py`` (drained biaxial, 2D discs or disc clumps, and a 3D variant) and
``direct_shear.py`` (split box, 3D clumps or spheres). They share :mod:`yade_cases.scene`
(materials and contact law, engines, clumps with the union's mass and inertia, time step, servo,
Love-Weber stress, guards, the run folder with history, snapshots, checkpoints, resume and
summary) and :mod:`yade_cases.sample` (templates, seeded clouds, the cache of compacted samples);
:mod:`yade_cases.strength` (pure numpy) turns a history into peak, critical state and dilation.
Study tables are in ``tables/``. Checks: ``binary_collision.py`` (linear contact law against
closed forms), ``clump_import.py`` (textClumps templates), ``clump_mass_check.py`` (clump mass
and inertia against closed forms), ``stress_check.py`` (Love-Weber from a snapshot against
getStress), ``state_roundtrip.py`` (save, reload, export).
"""
