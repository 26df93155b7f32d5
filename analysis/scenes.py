"""Two scenes of one test compared line by line: walls against a periodic cell (no YADE):
``python -m analysis.scenes RUNS_A RUNS_B --labels walls cell --out DIR``.

``RUNS_A`` and ``RUNS_B`` are folders of run folders (a study's collected runs,
``results/studies/<table>/runs``) whose tables share their descriptions
(``walls_vs_periodic.table`` repeats lines of ``size_2d.table``): a run of one is paired with the
run of the same name in the other, the same cloud (seed, shape, size, stress) in two scenes. Per
cell (shape x confining stress x particles), for each scene: how many runs finished and how many
met the critical-state criterion (:mod:`analysis.strength`), and the peak, critical and
end-window angles over the seeds with their 95 % intervals, and the late drift of the porosity
inside the sample (:data:`DRIFTS`: the central window's porosity per unit strain over the last
criterion window, from an analysed run's ``analysis.csv``; :func:`analysis.study_summary.drift`),
which tells a dilation of the interior from one of the walls' boundary layers; then the per-seed
differences B - A (:func:`analysis.intervals.paired_difference`), the critical one over the pairs
where both runs met the criterion.

Which scene gives the cell's critical-state values (:func:`verdict`):

1. ``neither`` when in neither scene the criterion held in at least half of the runs: at this
   size it is met by chance (the slope noise of small samples), and a larger size must decide;
2. else the one in which more runs met the criterion;
3. on a tie, B (the cell, free of the walls' boundary layers) when the paired critical difference
   is resolved (its interval excludes zero): the walls' value is then biased by their boundary;
4. else A (the walls): the same value within the interval, at the lower cost.

On a tie, fewer than two pairs that both met the criterion decide nothing (``undecided``). Writes
``DIR/scenes.csv``, ``scenes.md``, ``scenes.json``, ``fig_scenes.png`` (each pair's stress ratio and
volumetric strain against the axial strain) and ``scenes_provenance.json``.
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from shapes import records

from . import intervals, runs, study_summary

__all__ = ["pairs", "cells_of", "compare", "verdict", "markdown", "figure", "main"]

ANGLES = ("peak", "critical", "end")
#: The late drifts compared beside the angles: column -> its :mod:`analysis.study_summary` column.
DRIFTS = {"central_slope": "porosity_central_slope"}


def pairs(a: list[dict], b: list[dict]) -> list[tuple[dict, dict]]:
    """The runs of ``a`` and ``b`` (:func:`analysis.runs.load`) of the same name, both finished
    (``done``), sorted by name."""
    done = lambda rs: {r["name"]: r for r in rs if r["summary"].get("status") == "done"}  # noqa: E731
    da, db = done(a), done(b)
    return [(da[k], db[k]) for k in sorted(set(da) & set(db))]


def cells_of(a: list[dict], b: list[dict]) -> dict[tuple, list[tuple[dict, dict]]]:
    """The :func:`pairs` grouped by cell (:func:`analysis.runs.cell` of the first run: shape,
    confining stress in Pa, particles, inertial number) -> pairs, sorted by cell."""
    cells: dict[tuple, list[tuple[dict, dict]]] = {}
    for ra, rb in pairs(a, b):
        cells.setdefault(runs.cell(ra), []).append((ra, rb))
    return dict(sorted(cells.items()))


def _angle(summary: dict, which: str) -> float:
    if which == "critical" and not summary.get("critical_reached"):
        return math.nan
    return float(summary.get(f"{which}_friction_deg", math.nan))


def _drift(run: dict, column: str) -> float:
    """A run's late porosity drift (:data:`DRIFTS`' column), NaN where its folder was not analysed."""
    v = study_summary.late_columns(Path(run["folder"]))[column] if "folder" in run else ""
    return float(v) if v != "" else math.nan


def verdict(row: dict, labels=("A", "B")) -> str:
    """The scene that gives a cell's critical-state values (module docstring), ``neither`` or
    ``undecided``."""
    if 2 * max(row["critical_runs_a"], row["critical_runs_b"]) < row["pairs"]:
        return "neither"
    if row["critical_pairs"] < 2 and row["critical_runs_a"] == row["critical_runs_b"]:
        return "undecided"
    if row["critical_runs_a"] != row["critical_runs_b"]:
        return labels[0] if row["critical_runs_a"] > row["critical_runs_b"] else labels[1]
    low, high = row["critical_diff_low"], row["critical_diff_high"]
    return labels[1] if (low > 0 or high < 0) else labels[0]


def compare(a: list[dict], b: list[dict], labels=("A", "B")) -> list[dict]:
    """One row per cell of the paired runs (module docstring).

    Parameters
    ----------
    a, b : list of dict
        Runs of the two scenes (:func:`analysis.runs.load`).
    labels : (2,) str
        The scenes' names, for :func:`verdict`.

    Returns
    -------
    list of dict
        ``shape``, ``confining_stress_pa``, ``particles``, ``pairs``; per scene s in (a, b):
        ``critical_runs_s``, ``<angle>_mean_s`` and ``<angle>_half_width_s`` (degrees, 95 %),
        ``x_end_s`` (the mean loading variable at the end), ``central_slope_mean_s`` (the
        :data:`DRIFTS`, porosity per unit strain; NaN where no run of the cell was analysed); the
        differences B - A: ``<angle>_diff``, ``<angle>_diff_low``, ``<angle>_diff_high`` (and
        ``central_slope_diff...`` alike) and ``critical_pairs``; and ``verdict``.
    """
    out = []
    for (shape, stress, n, _), ps in cells_of(a, b).items():
        row = {"shape": shape, "confining_stress_pa": stress, "particles": n, "pairs": len(ps)}
        for side, k in (("a", 0), ("b", 1)):
            s = [p[k]["summary"] for p in ps]
            row[f"critical_runs_{side}"] = sum(bool(x.get("critical_reached")) for x in s)
            for which in ANGLES:
                m = intervals.mean_interval([_angle(x, which) for x in s])  # NaN (not reached) left out
                row[f"{which}_mean_{side}"], row[f"{which}_half_width_{side}"] = m["mean"], m["half_width"]
            row[f"x_end_{side}"] = sum(float(x.get("x_end", math.nan)) for x in s) / len(s)
            for name, column in DRIFTS.items():
                row[f"{name}_mean_{side}"] = intervals.mean_interval([_drift(p[k], column) for p in ps])["mean"]
        values = {w: [[_angle(p[k]["summary"], w) for p in ps] for k in (0, 1)] for w in ANGLES}
        values.update({name: [[_drift(p[k], column) for p in ps] for k in (0, 1)] for name, column in DRIFTS.items()})
        for which, (va, vb) in values.items():
            d = intervals.paired_difference(vb, va)  # a pair with a NaN left out
            row[f"{which}_diff"], row[f"{which}_diff_low"], row[f"{which}_diff_high"] = d["mean"], d["low"], d["high"]
            if which == "critical":
                row["critical_pairs"] = d["n"]
        row["verdict"] = verdict(row, labels)
        out.append(row)
    return out


def markdown(rows: list[dict], labels=("A", "B")) -> str:
    """The comparison as Markdown: each scene's angles +- 95 % half-widths and the paired differences."""
    f = intervals.pm

    def d(r, w, digits=1):
        if not math.isfinite(r[f"{w}_diff"]):
            return "-"
        if not math.isfinite(r[f"{w}_diff_low"]):  # one pair: no interval
            return f"{r[f'{w}_diff']:+.{digits}f}"
        return f"{r[f'{w}_diff']:+.{digits}f} [{r[f'{w}_diff_low']:+.{digits}f}, {r[f'{w}_diff_high']:+.{digits}f}]"

    def slope(v):
        return f"{v:+.3f}" if math.isfinite(v) else "-"
    A, B = labels
    out = [f"| shape | sigma (kPa) | particles | pairs | critical reached {A} / {B} | peak {A} | peak {B} | "
           f"peak {B} - {A} | critical {A} | critical {B} | critical {B} - {A} [pairs] | end {A} | end {B} | "
           f"end {B} - {A} | central porosity slope {A} / {B} | slope {B} - {A} | strain at end {A} / {B} | "
           f"critical values from |",
           "|" + "---|" * 18]
    for r in rows:
        out.append(f"| {r['shape']} | {r['confining_stress_pa'] / 1e3:g} | {r['particles']} | {r['pairs']} | "
                   f"{r['critical_runs_a']} / {r['critical_runs_b']} | "
                   f"{f(r['peak_mean_a'], r['peak_half_width_a'])} | {f(r['peak_mean_b'], r['peak_half_width_b'])} | "
                   f"{d(r, 'peak')} | {f(r['critical_mean_a'], r['critical_half_width_a'])} | "
                   f"{f(r['critical_mean_b'], r['critical_half_width_b'])} | {d(r, 'critical')} [{r['critical_pairs']}] | "
                   f"{f(r['end_mean_a'], r['end_half_width_a'])} | {f(r['end_mean_b'], r['end_half_width_b'])} | "
                   f"{d(r, 'end')} | {slope(r['central_slope_mean_a'])} / {slope(r['central_slope_mean_b'])} | "
                   f"{d(r, 'central_slope', 3)} | {r['x_end_a']:.3f} / {r['x_end_b']:.3f} | {r['verdict']} |")
    return "\n".join(out) + "\n"


def figure(a: list[dict], b: list[dict], labels=("A", "B")):
    """Per cell (a row), each pair's stress ratio q/p and volumetric strain against the loading
    variable: scene A solid, B dashed, one colour per pair; the end of a run that met the
    critical criterion marked with a dot."""
    from analysis.figures import distinct_colours, plt  # matplotlib only where a figure is drawn
    cells = cells_of(a, b)
    fig, axes = plt.subplots(len(cells), 2, figsize=(11, 3.8 * len(cells)), squeeze=False)
    for row, ((shape, stress, n, _), ps) in zip(axes, cells.items()):
        colours = distinct_colours(len(ps))
        for k, pair in enumerate(ps):
            for run, style, label in zip(pair, ("-", "--"), labels):
                h = run["history"]
                for ax, col in zip(row, ("stress_ratio", "eps_v")):
                    ax.plot(h["x"], h[col], style, color=colours[k], lw=0.8, label=f"{label} {run['name']}")
                    if run["summary"].get("critical_reached"):
                        ax.plot(h["x"][-1], h[col][-1], "o", color=colours[k], ms=4)
        row[0].set(xlabel="axial strain", ylabel="q/p", title=f"{shape}, {stress / 1e3:g} kPa, {n} particles")
        row[1].set(xlabel="axial strain", ylabel="volumetric strain (compression > 0)",
                   title=f"{labels[0]} solid, {labels[1]} dashed; dot: critical criterion met")
        row[0].legend(fontsize=6, ncol=2)
    fig.tight_layout()
    return fig


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m analysis.scenes", description=__doc__.splitlines()[0])
    ap.add_argument("runs_a", help="the first scene's run folders (e.g. results/studies/size_2d/runs)")
    ap.add_argument("runs_b", help="the second scene's, with the same descriptions (e.g. results/studies/walls_vs_periodic/runs)")
    ap.add_argument("--labels", nargs=2, default=("walls", "cell"), metavar=("A", "B"))
    ap.add_argument("--out", required=True)
    a = ap.parse_args(argv)
    (ra, fa), (rb, fb) = runs.load_each(a.runs_a), runs.load_each(a.runs_b)
    rows = compare(ra, rb, tuple(a.labels))
    if not rows:
        print(f"scenes: no run of {a.runs_a} has a finished namesake in {a.runs_b}", file=sys.stderr)
        return 2
    out, (A, B) = Path(a.out), a.labels
    records.write_csv(out / "scenes.csv", rows, list(rows[0]))
    records.write_json(out / "scenes.json", {"labels": [A, B], "cells": rows})
    records.write_text(out / "scenes.md", f"# {A} against {B}, run by run\n\n"
                       f"Runs of the same description paired (same seed, shape, size and stress). Angles in degrees: "
                       f"mean over the seeds +- the 95 % t-interval's half-width; differences {B} - {A} per seed with "
                       f"their 95 % interval; the critical angle over the runs that met the criterion. The central "
                       f"porosity slope: the porosity of the sample's middle half per unit strain over the last "
                       f"criterion window (a dilating interior > 0), the mean over the analysed runs. Which scene "
                       f"gives the critical values: neither when in neither the criterion held in half of the runs "
                       f"(met by chance at this size); else the one where more runs met it; on a tie {B} if the "
                       f"paired critical difference is resolved, else {A} (`analysis/scenes.py`).\n\n"
                       + markdown(rows, (A, B)))
    records.write_figure(out / "fig_scenes.png", figure(ra, rb, (A, B)), "analysis/scenes.py")
    used = [f for r in ra + rb for name in ("summary.json", "analysis.json", "analysis.csv")
            if (f := Path(r["folder"]) / name).is_file()]
    records.write_json(out / "scenes_provenance.json", records.provenance(used, {"runs_a": a.runs_a, "runs_b": a.runs_b,
                                                                                 "labels": [A, B]}))
    return 1 if fa or fb else 0


if __name__ == "__main__":
    sys.exit(main())
