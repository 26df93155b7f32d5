"""Peak and critical-state friction angles against the confining (or normal) stress, one line per
shape: the mean over the seeds +- its 95 % interval; end-window values, where no run met the
critical criterion, drawn hollow and never as critical."""
import sys

from . import headline
from .figures import cell_errorbars, distinct_colours, main, plt

#: The scenes whose studies get this figure (scripts/figures, the workflow, the README).
SCENES = ("biaxial", "periodic_biaxial", "direct_shear")


def build(study):
    cells = headline.cells(study)
    shapes = sorted({c["shape"] for c in cells})
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.2), sharey=True)
    rows = []
    for shape, colour in zip(shapes, distinct_colours(len(shapes))):
        mine = [c for c in cells if c["shape"] == shape]
        kpa = [c["confining_stress_pa"] / 1e3 for c in mine]
        for ax, which in ((a, "peak"), (b, "critical"), (b, "end")):
            drawn = cell_errorbars(ax, kpa, mine, which, color=colour, line=True,
                                   label=shape if which != "end" else f"{shape} (end window)")
            rows += [{"shape": shape, "stress_kpa": d["x"], **{k: d[k] for k in ("angle", "mean", "half_width", "runs")}}
                     for d in drawn]
    ticks = sorted({c["confining_stress_pa"] / 1e3 for c in cells})
    for ax, title in ((a, "peak"), (b, "critical state (hollow: end window, criterion not met)")):
        ax.set(xscale="log", xlabel="confining / normal stress (kPa)", title=title)
        ax.set_xticks(ticks, [f"{t:g}" for t in ticks])  # the measured stresses, not powers of ten
        ax.minorticks_off()
        ax.legend(fontsize=6, ncol=2)
    a.set_ylabel("friction angle (deg)")
    fig.suptitle("mean over the seeds +- its 95 % interval (no bar: one run)", fontsize=9)
    fig.tight_layout()
    return fig, rows


if __name__ == "__main__":
    sys.exit(main("friction_vs_stress", __doc__, build))
