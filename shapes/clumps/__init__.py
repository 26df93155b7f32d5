"""Stage 3: grains into clumps of overlapping spheres (or discs, in 2D), with a fidelity report.

:mod:`skeleton` places the spheres along a grain's skeleton (the default method), :mod:`euclidean`
is the distance-map method it is compared with, :mod:`planar` clumps 2D outlines into discs,
:mod:`sphere_union` gives the union's exact or sampled mass properties, :mod:`fidelity` measures a
clump against its grain, :mod:`flat` detects flat faces and splits a clump's error by region (face,
edge, corner), :mod:`library` writes and reads the clump files the YADE scenes load;
:mod:`cli` is ``scripts/make-clumps``, :mod:`curves` and :mod:`comparison` make the error-against-N
curves and the comparison with other methods, :mod:`plateau` what limits a refined clump's IoU
(``scripts/ellipsoid-plateau``). Grains come as :class:`shapes.geometry3d.solids.Solid`.
"""

__all__ = ["benchmark", "cli", "comparison", "curves", "euclidean", "favier", "ferellec", "fidelity", "flat", "library", "library_refinement", "planar", "plateau", "refine", "skeleton", "sphere_union"]
