"""Strong network: its share of the contacts and of the deviatoric stress against strain, and the
network of each run at the last snapshot (strong contacts in black, line width ~ f_n)."""
import math
import sys

import numpy as np
from matplotlib.collections import LineCollection

from . import contacts, snapshot
from .figures import label, main, plt, run_styles

#: The scenes whose studies get this figure (scripts/figures, the workflow, the README).
SCENES = ("biaxial", "periodic_biaxial", "direct_shear")


def build(study):
    n = len(study)
    cols = min(4, n)
    fig = plt.figure(figsize=(3.2 * cols, 3.4 + 3.4 * math.ceil(n / cols)))
    top = fig.add_subplot(math.ceil(n / cols) + 1, 2, 1)
    top2 = fig.add_subplot(math.ceil(n / cols) + 1, 2, 2)
    rows = []
    for k, (r, style) in enumerate(zip(study, run_styles(study))):
        a = r["analysis"]
        top.plot(a["strain"], a["strong_deviatoric_share"], lw=1, label=label(r), **style)
        top2.plot(a["strain"], a["strong_fraction"], lw=1, **style)
        rows += [{"run": r["name"], "strain": s, "strong_deviatoric_share": q, "strong_fraction": f}
                 for s, q, f in zip(a["strain"], a["strong_deviatoric_share"], a["strong_fraction"])]
        d = snapshot.load(snapshot.files(r["folder"])[-1])
        cs = contacts.merged(contacts.per_member(d))
        pos = {int(p): x for p, x in zip(d["particle_id"], d["particle_pos"])}
        seg = np.array([[pos[int(i)][:2], pos[int(j)][:2]] for i, j in cs["pairs"]])
        strong = contacts.strong(cs)
        ax = fig.add_subplot(math.ceil(n / cols) + 1, cols, cols + k + 1)
        ax.add_collection(LineCollection(seg[~strong], colors="0.75", linewidths=0.4))
        ax.add_collection(LineCollection(seg[strong], colors="k", linewidths=2.5 * cs["fn"][strong] / cs["fn"].max()))
        ax.autoscale()
        ax.set_aspect("equal")
        ax.set_axis_off()
        ax.set_title(label(r), fontsize=8)
    top.set(xlabel="strain", ylabel="strong share of q")
    top2.set(xlabel="strain", ylabel="strong share of contacts")
    top.legend(fontsize=6)
    fig.tight_layout()
    return fig, rows


if __name__ == "__main__":
    sys.exit(main("strong_network", __doc__, build, snapshots=True))
