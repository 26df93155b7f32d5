"""Peak and critical-state friction angles against each shape index of seed 2's eight shapes: the
mean over the seeds +- its 95 % interval per shape (and stress); end-window values, where no run
met the critical criterion, drawn hollow."""
import csv
import math
import sys
from pathlib import Path

from shapes import records
from shapes.characterize2d import index_table

from . import headline
from .figures import ANGLES, cell_errorbars, distinct_colours, main, plt, shape_name

#: The scenes whose studies get this figure (scripts/figures, the workflow, the README).
SCENES = ("biaxial", "periodic_biaxial")

INDEXES = records.RESULTS / "seed2_shapes" / "indexes.csv"
#: SF and AF come from seed 2's Table 1: no protocol of this project reproduces them
#: (docs/methods.md#46-sf-and-af).
TABLE1 = records.RESULTS / "seed2_shapes" / "table1.csv"
FROM_TABLE1 = ("sf", "af")


def shape_indexes(path: Path = INDEXES, table1: Path = TABLE1) -> dict:
    """Shape -> the indexes of :func:`shapes.characterize2d.index_table.friction_indexes` (the
    finest discretisation listed for each shape; SF and AF from Table 1); raises SystemExit naming
    a missing column."""
    names = [i.name for i in index_table.friction_indexes()]
    out = {}
    for src, cols in ((path, [k for k in names if k not in FROM_TABLE1]), (table1, [k for k in names if k in FROM_TABLE1])):
        with open(src, newline="") as f:
            rows = list(csv.DictReader(f))
        if rows and (missing := [k for k in cols if k not in rows[0]]):
            raise SystemExit(f"{src}: no column {missing[0]}; remake it with scripts/seed2-shapes --out {src.parent}")
        for r in sorted(rows, key=lambda r: float(r["n"])):
            out.setdefault(r["shape"], {}).update({k: float(r[k]) for k in cols})
    return out


def build(study):
    idx = shape_indexes()
    chosen = index_table.friction_indexes()
    cells = headline.cells(study)
    for c in cells:
        if (shape := shape_name(c["shape"])) not in idx:
            raise SystemExit(f"shape {shape!r} is not in {INDEXES}; this figure is for seed 2's shapes")
        c["index"] = idx[shape]
    stresses = sorted({c["confining_stress_pa"] for c in cells})
    colours = distinct_colours(len(stresses)) if len(stresses) > 1 else [None]
    ncol = 3
    fig, axes = plt.subplots(math.ceil(len(chosen) / ncol), ncol, figsize=(12, 3.5 * math.ceil(len(chosen) / ncol)),
                             squeeze=False)
    rows = []
    for ax, index in zip(axes.ravel(), chosen):
        k = index.name
        for j, stress in enumerate(stresses):
            mine = [c for c in cells if c["confining_stress_pa"] == stress]
            x = [c["index"][k] for c in mine]
            tag = f" {stress / 1e3:g} kPa" if len(stresses) > 1 else ""
            for which in ("peak", "critical", "end"):
                drawn = cell_errorbars(ax, x, mine, which, color=colours[j],
                                       label=ANGLES[which][0] + tag)
                rows += [{"index": k, "index_value": d["x"], "confining_stress_pa": stress,
                          **{q: d[q] for q in ("angle", "mean", "half_width", "runs")}} for d in drawn]
        for c in cells:
            ax.annotate(shape_name(c["shape"]), (c["index"][k], c["peak_mean"]), fontsize=6, xytext=(2, 2),
                        textcoords="offset points")
        ax.set(xlabel=index.label, ylabel="friction angle (deg)")
    for ax in axes.ravel()[len(chosen):]:
        ax.set_visible(False)
    axes[0, 0].legend(fontsize=7)
    fig.suptitle("mean over the seeds +- 95 % interval (no bar: one run); SF and AF from seed 2's Table 1", fontsize=9)
    fig.tight_layout()
    return fig, rows


if __name__ == "__main__":
    sys.exit(main("friction_vs_shape", __doc__, build, extra_inputs=[INDEXES, TABLE1]))
