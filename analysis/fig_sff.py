"""SFF accuracy: predicted q/p (first order and exact) against the contacts' q/p along each test,
and the relative error at peak and over the critical window per run (over the end window, and so
marked, for a run that did not reach the critical state)."""
import sys

import numpy as np

from .figures import label, main, plt, run_styles
from .study_summary import sff_errors

#: The scenes whose studies get this figure (scripts/figures, the workflow, the README).
SCENES = ("biaxial", "periodic_biaxial", "direct_shear")


def build(study):
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.4))
    rows = []
    for r, style in zip(study, run_styles(study)):
        an = r["analysis"]
        a.plot(an["stress_ratio_contacts"], an["sff_exact"], "o", ms=3, label=label(r), color=style["color"])
        a.plot(an["stress_ratio_contacts"], an["sff_first_order"], "x", ms=3, color=style["color"])
        s = r["analysis_summary"]
        rows.append({"run": r["name"], "window": s.get("window_kind", "end"),  # the late window: critical or end
                     **{f"{k}_at_{'window' if w == 'late' else w}": v for (k, w), v in sff_errors(s).items()}})
    top = max(max(np.nanmax(r["analysis"]["stress_ratio_contacts"]) for r in study), 0.1)
    a.plot([0, top], [0, top], "k-", lw=0.8)
    a.fill_between([0, top], [0, 0.9 * top], [0, 1.1 * top], color="0.9")
    a.set(xlabel="q/p of the contacts (Love-Weber)", ylabel="SFF prediction (o exact, x first order)")
    a.legend(fontsize=6)
    x = np.arange(len(rows))
    for k, (key, mark) in enumerate((("sff_exact_at_peak", "o"), ("sff_exact_at_window", "s"),
                                     ("sff_first_order_at_peak", "^"), ("sff_first_order_at_window", "v"))):
        b.plot(x, [100 * r[key] for r in rows], mark,
               label=key.replace("_", " ").replace("at window", "at critical (open: end) window"))
    for i, r in enumerate(rows):  # runs short of the critical state: their window is the end one
        if r["window"] != "critical":
            b.annotate("end", (i, 100 * r["sff_exact_at_window"]), fontsize=6)
    b.axhspan(-10, 10, color="0.9")
    b.set_xticks(x, [r["run"] for r in rows], rotation=45, fontsize=7)
    b.set(ylabel="relative error (%)")
    b.legend(fontsize=7)
    fig.tight_layout()
    return fig, rows


if __name__ == "__main__":
    sys.exit(main("sff", __doc__, build))
