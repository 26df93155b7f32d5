"""Stress ratio and volume change against the loading variable, one curve per run."""
import sys

from analysis import strength

from .figures import label, main, plt, run_styles
from .runs import kind

#: The scenes whose studies get this figure (scripts/figures, the workflow, the README).
SCENES = ("biaxial", "periodic_biaxial", "direct_shear")
#: The most rows of a run in the figure's data (``fig_curves.csv``): a 40 % run has 11 600 history
#: rows, and 22 of them made the data 5 MB; its own ``history.csv`` keeps every row.
DATA_ROWS = 1000


def every(n: int, most: int = DATA_ROWS) -> list[int]:
    """Indices of at most about ``most`` of ``n`` rows, evenly strided, the last always kept."""
    step = max(1, -(-n // most))
    return sorted(set(range(0, n, step)) | ({n - 1} if n else set()))


def build(study):
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.2))
    rows = []
    for r, style in zip(study, run_styles(study)):
        h = r["history"]
        biax = kind(r) == "biaxial"
        x, v = h["x"], strength.volume_column(h, kind(r))
        a.plot(x, h["stress_ratio"], lw=1, label=label(r), **style)
        b.plot(x, v, lw=1, **style)
        rows += [{"run": r["name"], "x": x[i], "stress_ratio": h["stress_ratio"][i], "volume": v[i]} for i in every(len(x))]
    a.set(xlabel="axial strain" if biax else "shear displacement / L",
          ylabel="(s1 - s3) / (s1 + s3)" if biax else "tau / sigma_n")
    b.set(xlabel=a.get_xlabel(), ylabel="volumetric strain (contraction +)" if biax else "vertical displacement / L (dilation +)")
    a.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    return fig, rows


if __name__ == "__main__":
    sys.exit(main("curves", __doc__, build))
