"""Fabric and force anisotropies (a_c, a_n, a_t, a_l; signed, tensor estimators) against strain."""
import sys

from .figures import label, main, plt, run_styles

#: The scenes whose studies get this figure (scripts/figures, the workflow, the README).
SCENES = ("biaxial", "periodic_biaxial", "direct_shear")


def build(study):
    fig, axes = plt.subplots(1, 4, figsize=(15, 3.8), sharex=True)
    rows = []
    for r, style in zip(study, run_styles(study)):
        a = r["analysis"]
        for ax, k in zip(axes, "cntl"):
            ax.plot(a["strain"], a[f"a_{k}"], lw=1, marker=".", label=label(r), **style)
        rows += [{"run": r["name"], "strain": a["strain"][i], **{f"a_{k}": a[f"a_{k}"][i] for k in "cntl"}}
                 for i in range(len(a["strain"]))]
    for ax, k in zip(axes, "cntl"):
        ax.set(xlabel="strain", ylabel=f"a_{k}")
    axes[0].legend(fontsize=6)
    fig.tight_layout()
    return fig, rows


if __name__ == "__main__":
    sys.exit(main("anisotropies", __doc__, build))
