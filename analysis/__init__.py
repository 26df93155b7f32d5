"""Analysis of saved states (stress, fabric, anisotropies, networks, localisation).

Never imports YADE: it reads the plain-array snapshots the scenes write (:mod:`snapshot`) and the
run folders (:mod:`runs`). :mod:`stress`, :mod:`fabric`, :mod:`contacts`, :mod:`forces` and
:mod:`localisation` and :mod:`packing` compute from snapshots; :mod:`strength`, :mod:`intervals`,
:mod:`size`, :mod:`seeds` (the seeds an interval needs) and :mod:`strain_length` (is the loading long enough) and :mod:`ensemble` (the critical state on the seeds' mean curves) from histories and study tables, :mod:`scenes` two scenes of one test; :mod:`analyze` is ``scripts/analyze``; each
``fig_*.py`` is one study figure (registry and shared code: :mod:`figures`); :mod:`study_summary`,
:mod:`numerics`, :mod:`report` and :mod:`benchmark` make the tables, the numerical-quality figures,
``results/REPORT.md`` and the timings; :mod:`vtk_files` is ``scripts/export-vtk``. Conventions: SI
units, compression positive.
"""

__all__ = ["analyze", "benchmark", "contacts", "ensemble", "fabric", "figures", "forces", "headline", "intervals", "loading", "localisation", "numerics",
           "packing", "rate", "report", "scenes", "seeds", "size", "strain_length", "strength",
           "runs", "snapshot", "stress", "study_summary", "vtk_files"]
