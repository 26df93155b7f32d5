"""The critical state of a study cell judged on its seeds' mean curves (no YADE):
``python -m analysis.ensemble RUNS[,RUNS...] --out DIR``.

The criterion of :func:`analysis.strength.critical_state` judges one run's last window. At the
sizes this machine affords, a run's window slopes scatter about as much as the thresholds
(docs/methods.md, the 20 % window): a run of a cell that is at critical state can fail on a
fluctuation, and one that is not can pass on a quiet stretch. The seeds of one cell are
independent samples of the same material, so the mean of their curves (the mobilised ratio and
the volume measure, each run interpolated on a common grid of the loading variable up to the
shortest run's end) has fluctuations about 1/sqrt(seeds) of one run's: the same criterion, with
the same thresholds and window, applied to that mean tells whether the *cell* reached the critical
state. Where it holds, the critical angle is given per seed over the mean's critical window, with
the seeds' 95 % t-interval (the end window's, never called critical, where it does not).

This is evidence beside each run's own verdict, which stays what the headline tables use. A cell
must not hold one sample twice: two runs of one seed are refused, except that where one run
continues the other (the same sample taken on from 40 % to 60 % by another table) the continuation
is kept in its place (:func:`analysis.size.load_series`).

Where one cell's shape, stress, rate and scene come at several sizes, :func:`size_steps` gives the
change of that angle from each size to the next with the Welch interval of
:func:`analysis.size.steps`, judged against the critical angle's size tolerance (1 degree) only
where the mean curves are critical at both sizes.

Writes ``DIR/ensemble.json``, ``ensemble.md``, ``fig_ensemble.png`` (each cell's seeds and their
mean, the verdict's window shaded) and ``ensemble_provenance.json``.
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

from shapes import records

from . import intervals, loading, runs, size, strength

__all__ = ["mean_curves", "judge", "groups", "cells", "size_steps", "steps_markdown", "figure", "markdown", "main"]


def mean_curves(histories: list[dict], kind: str) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[np.ndarray]]:
    """The seeds' mean mobilised ratio and volume measure on a common grid.

    Parameters
    ----------
    histories : list of dict
        One history per run (column name -> (n_i,) values with ``x``, ``stress_ratio`` and the
        volume columns of :func:`analysis.strength.volume_column`), x increasing.
    kind : str
        ``biaxial`` or ``shear``.

    Returns
    -------
    x : (m,) array
        From 0 (the largest first x) to the shortest run's last x, at the median spacing of the
        runs' rows (units of x).
    mobilised, volume : (m,) arrays
        The means over the runs of each interpolated curve.
    each : list of (m,) arrays
        Each run's interpolated mobilised ratio (the per-seed window means come from these).
    """
    xs = [np.asarray(h["x"], float) for h in histories]
    lo, hi = max(x[0] for x in xs), min(x[-1] for x in xs)
    step = float(np.median([np.median(np.diff(x)) for x in xs]))
    if not (hi > lo and step > 0):
        raise ValueError(f"the runs' loadings do not overlap (common x from {lo:g} to {hi:g}, step {step:g})")
    grid = np.linspace(lo, hi, int(round((hi - lo) / step)) + 1)
    m = [np.interp(grid, x, np.asarray(h["stress_ratio"], float)) for x, h in zip(xs, histories)]
    v = [np.interp(grid, x, strength.volume_column(h, kind)) for x, h in zip(xs, histories)]
    return grid, np.mean(m, axis=0), np.mean(v, axis=0), m


def judge(cell_runs: list[dict]) -> dict:
    """One cell's seeds judged on their mean curves (module docstring).

    Parameters
    ----------
    cell_runs : list of dict
        Finished runs (:func:`analysis.runs.load`) of one cell, one per seed, judged under one
        criterion (:func:`analysis.runs.criterion`).

    Returns
    -------
    dict
        ``seeds``, ``runs_reached`` (how many met the criterion alone), ``x_end`` (the common end),
        ``reached`` and ``reason`` (the mean curves' verdict), ``ratio_slope`` and ``volume_slope``
        (their slopes over the end window, per unit x), ``dilatancy_deg``, the ``criterion``,
        ``window`` ([x_start, x_end]: the mean's critical window where reached, else its end
        window), ``mean_curve_friction_deg`` (the angle of the mean ratio over it) and ``angle``
        (:func:`analysis.intervals.mean_interval` of each seed's angle over that window, degrees).

    Raises
    ------
    ValueError
        Two runs of one seed, runs of different loading kinds or criteria, or no common loading.
    """
    seeds = [int(r["params"]["seed"]) for r in cell_runs]
    if len(set(seeds)) < len(seeds):
        twice = sorted({s for s in seeds if seeds.count(s) > 1})
        raise ValueError(f"seed(s) {twice} twice in one cell ({', '.join(r['name'] for r in cell_runs)}): the same sample "
                         "loaded in two studies; give one of the folders")
    kinds = {runs.kind(r) for r in cell_runs}
    crits = {tuple(sorted(runs.criterion(r).items())) for r in cell_runs}
    if len(kinds) > 1 or len(crits) > 1:
        raise ValueError(f"the cell's runs were judged differently (kinds {sorted(kinds)}, criteria {sorted(crits)})")
    kind, crit = kinds.pop(), dict(crits.pop())
    x, m, v, each = mean_curves([r["history"] for r in cell_runs], kind)
    c = strength.critical_state(x, m, v, kind, **crit)
    lo, hi = c["critical_window"] if c["critical_reached"] else c["end_window"]
    inside = (x >= lo - 1e-12) & (x <= hi + 1e-12)
    return {"seeds": len(cell_runs), "runs_reached": sum(bool(r["summary"].get("critical_reached")) for r in cell_runs),
            "x_end": float(x[-1]), "reached": bool(c["critical_reached"]), "reason": c["critical_reason"],
            "ratio_slope": float(c["ratio_slope"]), "volume_slope": float(c["volume_slope"]),
            "dilatancy_deg": float(strength.dilatancy_deg(c["volume_slope"], kind)), "criterion": crit,
            "window": [float(lo), float(hi)],
            "mean_curve_friction_deg": float(loading.friction_deg(np.mean(m[inside]), kind)),
            "angle": intervals.mean_interval([float(loading.friction_deg(np.mean(e[inside]), kind)) for e in each])}


#: The keys of a cell, in the order of :func:`groups`' keys (scene, then :func:`analysis.runs.cell`).
CELL_KEYS = ("scene", "shape", "confining_stress_pa", "particles", "inertial")


def groups(loaded: list[dict]) -> dict[tuple, list[dict]]:
    """The finished runs of each cell (scene, shape, confining stress, particles, inertial number:
    :func:`analysis.runs.cell`) that has at least two, in that order."""
    out: dict[tuple, list] = {}
    for r in loaded:
        if r["summary"].get("status") == "done":
            out.setdefault((r["params"].get("scene", ""), *runs.cell(r)), []).append(r)
    return {k: g for k, g in sorted(out.items()) if len(g) >= 2}


def cells(loaded: list[dict]) -> list[dict]:
    """:func:`judge` of every cell of :func:`groups`."""
    return [{**dict(zip(CELL_KEYS, k)), "runs": sorted(r["name"] for r in g), **judge(g)} for k, g in groups(loaded).items()]


def size_steps(rows: list[dict]) -> list[dict]:
    """The change of the seeds' angle over the mean curves' window from each size to the next.

    Parameters
    ----------
    rows : list of dict
        :func:`cells` output.

    Returns
    -------
    list of dict
        Per series (scene, shape, confining stress, inertial number) with two sizes or more, per
        consecutive pair: those four keys, ``particles`` and ``particles_next``, ``change`` (next
        minus this, degrees) and ``half_width`` (95 %, Welch: :func:`analysis.size.steps`),
        ``both_critical`` (the mean curves critical at both sizes: else the change is of an end
        window and judges nothing), ``tolerance_deg`` (the critical angle's,
        :data:`analysis.size.TOLERANCE`) and ``verdict``: ``within`` (the whole interval inside
        the tolerance), ``provisional`` (the mean change alone), ``outside``, or ``not judged``.
    """
    series: dict[tuple, list[dict]] = {}
    for r in rows:
        series.setdefault((r["scene"], r["shape"], r["confining_stress_pa"], r["inertial"]), []).append(r)
    tol = size.TOLERANCE["critical_friction_deg"]
    out = []
    for (scene, shape, stress, inertial), g in sorted(series.items()):
        g = sorted(g, key=lambda r: r["particles"])
        for a, b, st in zip(g, g[1:], size.steps([{"particles": r["particles"], **r["angle"]} for r in g])):
            both = a["reached"] and b["reached"]
            verdict = size.step_verdict(st, tol) if both else "not judged"
            out.append({"scene": scene, "shape": shape, "confining_stress_pa": stress, "inertial": inertial, **st,
                        "both_critical": both, "tolerance_deg": tol, "verdict": verdict})
    return out


def steps_markdown(steps: list[dict]) -> str:
    """:func:`size_steps` as a Markdown table (degrees)."""
    out = ["| scene | shape | stress (kPa) | N -> next | change (deg, 95 %) | measured on | tolerance | verdict |",
           "|---|---|---|---|---|---|---|---|"]
    for s in steps:
        out.append(f"| {s['scene']} | {s['shape']} | {s['confining_stress_pa'] / 1e3:g} | {s['particles']} -> "
                   f"{s['particles_next']} | {intervals.pm(s['change'], s['half_width'], 2)} | "
                   f"{'critical windows' if s['both_critical'] else 'an end window (not critical at both sizes)'} | "
                   f"{s['tolerance_deg']:g} | {s['verdict']} |")
    return "\n".join(out) + "\n"


def figure(loaded: list[dict], rows: list[dict]):
    """Per cell (a row of panels), q/p and the volumetric strain against x: each seed thin, their
    mean thick, the window the verdict was taken over shaded (green: critical, grey: the end window)."""
    from analysis.figures import plt  # matplotlib only where a figure is drawn
    cellruns = groups(loaded)
    fig, axes = plt.subplots(len(rows), 2, figsize=(11, 2.8 * len(rows)), squeeze=False)
    for (ax_m, ax_v), row in zip(axes, rows):
        g = cellruns[tuple(row[k] for k in CELL_KEYS)]  # the row's own runs, whatever the order
        kind = runs.kind(g[0])
        x, m, v, _ = mean_curves([r["history"] for r in g], kind)
        for r in g:
            h = r["history"]
            ax_m.plot(h["x"], h["stress_ratio"], lw=0.5, alpha=0.5)
            ax_v.plot(h["x"], strength.volume_column(h, kind), lw=0.5, alpha=0.5)
        ax_m.plot(x, m, "k", lw=1.5, label="mean of the seeds")
        ax_v.plot(x, v, "k", lw=1.5)
        for ax in (ax_m, ax_v):
            ax.axvspan(*row["window"], color="tab:green" if row["reached"] else "0.8", alpha=0.25, lw=0)
        title = (f"{row['scene']} {row['shape']} {row['confining_stress_pa'] / 1e3:g} kPa n{row['particles']}, "
                 f"{row['seeds']} seeds: " + ("critical" if row["reached"] else "not critical")
                 + f" {intervals.pm(row['angle']['mean'], row['angle']['half_width'], 2)} deg")
        ax_m.set(ylabel="mobilised ratio", title=title)
        ax_m.title.set_fontsize(8)
        ax_v.set(ylabel="volume measure (contraction +)")
        ax_m.legend(fontsize=7)
    for ax in axes[-1]:
        ax.set_xlabel("loading variable x (axial strain)")
    fig.tight_layout()
    return fig


def markdown(rows: list[dict]) -> str:
    """The cells as a Markdown table (angles in degrees, slopes per unit x)."""
    out = ["| scene | shape | stress (kPa) | particles | I | seeds | met alone | to x | mean curves | q/p slope | "
           "dilatancy (deg) | window | angle over it (deg, 95 %) |", "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        a, c = r["angle"], r["criterion"]
        verdict = "critical" if r["reached"] else "not critical ({})".format(r["reason"].replace("|", "\\|"))
        i = f"{r['inertial']:g}" if r["inertial"] > 0 else "-"
        out.append(f"| {r['scene']} | {r['shape']} | {r['confining_stress_pa'] / 1e3:g} | {r['particles']} | {i} | {r['seeds']} | "
                   f"{r['runs_reached']} | {r['x_end']:.3f} | {verdict} | {r['ratio_slope']:.3f} ({c['ratio_rate']:g}) | "
                   f"{r['dilatancy_deg']:.2f} | {r['window'][0]:.3f}-{r['window'][1]:.3f} | "
                   f"{intervals.pm(a['mean'], a['half_width'], 2)}{'' if r['reached'] else ' (end window)'} |")
    return "\n".join(out) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m analysis.ensemble", description=__doc__.splitlines()[0])
    ap.add_argument("runs_dirs", help="folders of run folders of one scene, comma-separated (results/studies/<table>/runs; "
                                      "analysis.size.load_series)")
    ap.add_argument("--out", required=True)
    a = ap.parse_args(argv)
    folders = [Path(p) for p in a.runs_dirs.split(",") if p]
    missing = [str(p) for p in folders if not p.is_dir()]
    if missing:
        ap.error(f"no such folder of run folders: {', '.join(missing)}")
    try:
        loaded, failures, where = size.load_series([str(f) for f in folders])  # one scene, no run twice
        rows = cells(loaded)
    except (runs.RunError, ValueError) as err:
        print(f"ensemble: {err}", file=sys.stderr)
        return 2
    if not rows:
        print(f"ensemble: no cell with two finished runs under {a.runs_dirs}; nothing written")
        return 1 if failures else 0
    out = Path(a.out)
    steps = size_steps(rows)
    records.write_json(out / "ensemble.json", {"cells": rows, "size_steps": steps})
    records.write_figure(out / "fig_ensemble.png", figure(loaded, rows), "analysis/ensemble.py")
    records.write_text(out / "ensemble.md", "# The critical state on the seeds' mean curves\n\n"
                       "Per cell, the mobilised ratio and the volume of its seeds averaged on a common grid of x and "
                       "judged by the runs' own critical-state criterion (analysis/ensemble.py); 'met alone': the runs "
                       "that met it on their own curve; the angle is each seed's over the mean curves' critical window "
                       "(their end window where they are not critical), mean +- 95 % t-interval.\n\n" + markdown(rows)
                       + ("\n## From each size to the next\n\nThe change of that angle (Welch 95 % interval, "
                          "analysis.size.steps), judged against the critical angle's size tolerance only where the "
                          "mean curves are critical at both sizes.\n\n" + steps_markdown(steps) if steps else ""))
    used = [w / f for r, w in zip(loaded, where) if r["summary"].get("status") == "done"
            for f in ("params.json", "summary.json", "history.csv")]
    records.write_json(out / "ensemble_provenance.json", records.provenance(used, {"runs_dirs": a.runs_dirs}))
    print(f"ensemble: {len(rows)} cells -> {out / 'ensemble.md'}")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
