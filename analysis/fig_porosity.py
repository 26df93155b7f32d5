"""Porosity against strain, of the whole sample (the walls' or the cell's volume) and of its
central window (the middle half along each axis), one curve per run, with the summary's drift over
the late window: where the two part, the walls' boundary layers make the difference."""
import sys

from . import study_summary
from .figures import label, main, plt, run_styles

#: The scenes whose studies get this figure (scripts/figures, the workflow, the README).
SCENES = ("biaxial", "periodic_biaxial")


def build(study):
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.2), sharey=True)
    rows = []
    for k, (r, style) in enumerate(zip(study, run_styles(study))):
        an = r["analysis"]
        window = r["analysis_summary"].get("window_used")
        drift = study_summary.drift(an["strain"], an["porosity_walls"], an["porosity_central"], window)
        slopes = (f" ({drift['porosity_walls_slope']:+.3f}, {drift['porosity_central_slope']:+.3f})"
                  if drift["porosity_walls_slope"] != "" else "")
        a.plot(an["strain"], an["porosity_walls"], lw=1, label=label(r) + slopes, **style)
        b.plot(an["strain"], an["porosity_central"], lw=1, **style)
        if window and k == 0:
            for ax in (a, b):
                ax.axvspan(*window, color="0.9", zorder=0)
        rows += [{"run": r["name"], "strain": s, "porosity_walls": w, "porosity_central": c, **drift}
                 for s, w, c in zip(an["strain"], an["porosity_walls"], an["porosity_central"])]
    a.set(xlabel="axial strain", ylabel="porosity", title="whole sample (walls or cell)")
    b.set(xlabel="axial strain", title="central window (middle half of each axis)")
    a.legend(fontsize=6, title="run (late-window slopes: sample, centre)", title_fontsize=6)
    fig.suptitle("shaded: the first run's late window (critical or end)", fontsize=8)
    fig.tight_layout()
    return fig, rows


if __name__ == "__main__":
    sys.exit(main("porosity", __doc__, build))
