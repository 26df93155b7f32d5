"""Summary table and curves of one study table's runs: ``scripts/summarise-runs RUNS/TABLE --out DIR``.

Writes ``DIR/summary.csv`` and ``summary.md`` (status, peak and critical-state friction angles,
dilation angle, strains where they were taken, servo error, porosity, overlaps, particles) and
``DIR/fig_curves.png`` (mobilised friction and volume change against the loading variable), with
``DIR/provenance.json``. Reads only the run folders (never YADE); editing the figure reruns no DEM.
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from shapes import records  # noqa: E402

from . import runs  # noqa: E402

COLUMNS = ["run", "status", "peak_friction_deg", "peak_at", "critical_friction_deg", "critical_reached",
           "critical_window", "dilation_deg", "servo_max_error", "porosity0", "mean_overlap_over_d50",
           "inertial_number_max", "n_particles"]


def rows(table: list[dict]) -> list[dict]:
    out = []
    for r in table:
        s = r["summary"]
        row = {"run": r["name"], "status": s["status"][:60]}
        for k in COLUMNS[2:]:
            row[k] = s.get(k, s.get("sigma3_max_error", s.get("sigma_n_max_error")) if k == "servo_max_error" else "")
        out.append(row)
    return out


def curves(table: list[dict]):
    """Figure: mobilised friction (sin or tan phi) and volume change against the loading variable."""
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.2))
    for r in table:
        h = r["history"]
        if not h:
            continue
        x, xl, vl, v, yl = ((h["eps1"], "axial strain", "volumetric strain (contraction +)", h["eps_v"], "(s1 - s3)/(s1 + s3)")
                            if "eps1" in h else
                            (h["x"], "shear displacement / L", "vertical displacement / L (dilation +)", h["dilation"],
                             "tau / sigma_n"))
        a.plot(x, h["stress_ratio"], lw=1, label=r["name"])
        b.plot(x, v, lw=1)
    a.set(xlabel=xl, ylabel=yl)
    b.set(xlabel=xl, ylabel=vl)
    a.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    return fig


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="scripts/summarise-runs", description=__doc__.splitlines()[0])
    ap.add_argument("table_dir", help="RUNS_ROOT/<table>")
    ap.add_argument("--out", required=True)
    a = ap.parse_args(argv)
    table = runs.load_table(a.table_dir)
    out = Path(a.out)
    body = rows(table)
    records.write_csv(out / "summary.csv", body, COLUMNS)
    fmt = lambda v: f"{v:.3g}" if isinstance(v, float) and math.isfinite(v) else str(v)  # noqa: E731
    md = ["| " + " | ".join(COLUMNS) + " |", "|" + "---|" * len(COLUMNS)]
    md += ["| " + " | ".join(fmt(r[k]) for k in COLUMNS) + " |" for r in body]
    records.write_text(out / "summary.md", f"# Runs of {Path(a.table_dir).name}\n\n" + "\n".join(md) + "\n")
    records.write_figure(out / "fig_curves.png", curves(table), "analysis/study_summary.py")
    inputs = [Path(a.table_dir) / r["name"] / f for r in table for f in ("summary.json", "history.csv")]
    records.write_json(out / "provenance.json", records.provenance(inputs, {"table_dir": a.table_dir}))
    print(f"[summarise-runs] {len(table)} runs -> {out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
