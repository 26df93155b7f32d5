"""PDF of f_n / <f_n> at peak and at the last snapshot (critical state), with the fitted exponents."""
import sys

import numpy as np

from . import contacts, forces, snapshot
from .figures import label, main, plt, run_styles

#: The scenes whose studies get this figure (scripts/figures, the workflow, the README).
SCENES = ("biaxial", "periodic_biaxial", "direct_shear")


def nearest_snapshot(run, strain):
    k = int(np.argmin(np.abs(run["analysis"]["strain"] - strain)))
    return run["folder"] / str(run["analysis"]["snapshot"][k])


def build(study):
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), sharey=True)
    rows = []
    for r, style in zip(study, run_styles(study)):
        for ax, when, strain in ((axes[0], "peak", r["summary"]["peak_at"]), (axes[1], "critical", r["analysis"]["strain"][-1])):
            d = snapshot.load(nearest_snapshot(r, strain))
            pdf = forces.pdf(contacts.merged(contacts.per_member(d))["fn"])
            ax.semilogy(pdf["x"], np.where(pdf["p"] > 0, pdf["p"], np.nan), lw=1,
                        label=f"{label(r)} (beta {pdf['beta']:.2f})", **style)
            rows += [{"run": r["name"], "state": when, "x": x, "pdf": p, "beta": pdf["beta"], "alpha": pdf["alpha"]}
                     for x, p in zip(pdf["x"], pdf["p"])]
    for ax, t in zip(axes, ("peak", "last snapshot (critical state)")):
        ax.set(xlabel="f_n / <f_n>", title=t)
        ax.legend(fontsize=6)
    axes[0].set_ylabel("PDF")
    fig.tight_layout()
    return fig, rows


if __name__ == "__main__":
    sys.exit(main("force_pdf", __doc__, build, snapshots=True))
