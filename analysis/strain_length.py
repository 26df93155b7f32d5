"""Is the loading long enough? Each run longer than a cut is judged twice, paired on its own sample:
with its history cut at ``x_cut`` (the shorter test it began as) and at its own end.

A run extended from 40 % to 60 % axial strain (:func:`yade_cases.runfolder.extends`) keeps its
first 40 % as they were, so its history cut at 0.4 is the 40 % test. Both ends are judged by the
same critical-state criterion (the run's: :func:`analysis.runs.criterion`, windows of 20 %): which
of them meet it, the end-window angle at each, and per cell (shape, stress, particles) the paired
change of that angle from the cut to the end with its 95 % t-interval over the seeds. A longer
loading is needed where the criterion fails at the cut; it is enough where the criterion holds at
the end.

Run: ``python -m analysis.strain_length RUNS_DIR --out DIR [--cut 0.4]``: ``DIR/strain_length.md``
and ``.json`` (nothing when no run is longer than the cut).
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

from shapes import records

from . import intervals, runs, strength
from .intervals import number

__all__ = ["judged_at", "paired", "cells", "markdown", "main", "CUT"]

#: The shorter loading the runs are cut to by default: the 40 % axial strain of the first size series.
CUT = 0.4


def judged_at(history: dict, kind: str, x_end: float, **criterion) -> dict:
    """:func:`analysis.strength.summarise_history` of the rows with x <= ``x_end`` (a shorter test).

    Parameters
    ----------
    history : dict
        Column name -> (n,) values with the generic columns (``x``, ``stress_ratio``, volume).
    kind : str
        ``biaxial`` or ``shear``.
    x_end : float
        The cut (units of ``x``: axial strain, or displacement over the box length).
    **criterion
        The keyword arguments of :func:`analysis.strength.critical_state`.

    Returns
    -------
    dict
        The summary keys of the shorter test, with ``end_dilatancy_deg`` (degrees, dilation positive).
    """
    x = np.asarray(history["x"], float)
    keep = x <= x_end + 1e-9
    cut = {k: np.asarray(v)[keep] for k, v in history.items()}
    s = strength.summarise_history(cut, kind, **criterion)
    s["end_dilatancy_deg"] = float(strength.dilatancy_deg(s["volume_slope"], kind))
    return s


def paired(run: dict, cut: float) -> dict | None:
    """One run judged at ``cut`` and at its end (None when its loading did not ask for more than
    the cut: its ``strain``, or ``displacement``, in ``params.json``; a 40 % run's last row lies a
    step past 0.4): its cell, seed, and per length ``x_end``, ``critical_reached``,
    ``critical_friction_deg``, ``end_friction_deg``, ``ratio_slope``, ``end_dilatancy_deg``."""
    x = np.asarray(run["history"]["x"], float)
    target = next((float(run["params"][k]) for k in ("strain", "displacement") if k in run["params"]), math.nan)
    if not len(x) or not target > cut + 1e-9 or x[-1] <= cut + 1e-9:
        return None
    kind, crit = runs.kind(run), runs.criterion(run)
    keys = ("critical_reached", "critical_friction_deg", "end_friction_deg", "ratio_slope", "end_dilatancy_deg")
    out = {"run": run["name"], "cell": runs.cell(run)[:3], "seed": runs.describe(run)["seed"]}
    for label, x_end in (("cut", cut), ("end", float(x[-1]))):
        s = judged_at(run["history"], kind, x_end, **crit)
        out[label] = {"x_end": float(x[x <= x_end + 1e-9][-1]), **{k: s[k] for k in keys}}
    return out


def cells(pairs: list[dict]) -> list[dict]:
    """Per cell (shape, stress in Pa, particles): the seeds, how many meet the criterion at the cut
    and at the end, and the paired change of the end-window angle (end minus cut, degrees) with its
    95 % t-interval (:func:`analysis.intervals.mean_interval`)."""
    out = []
    for key in sorted({tuple(p["cell"]) for p in pairs}):
        group = [p for p in pairs if tuple(p["cell"]) == key]
        change = intervals.mean_interval([p["end"]["end_friction_deg"] - p["cut"]["end_friction_deg"] for p in group])
        out.append({"shape": key[0], "confining_stress_pa": key[1], "particles": key[2], "seeds": len(group),
                    "reached_at_cut": sum(bool(p["cut"]["critical_reached"]) for p in group),
                    "reached_at_end": sum(bool(p["end"]["critical_reached"]) for p in group),
                    "end_angle_change_deg": change})
    return out


def markdown(pairs: list[dict], summary: list[dict], cut: float) -> str:
    """The per-run and per-cell tables."""
    lines = [f"Each run judged at x = {cut:g} (its history cut there) and at its end, by the same criterion "
             "(analysis/strain_length.py). Angles in degrees; slopes per unit x; dilatancy positive when "
             "dilating.", "",
             "| run | at | reached | critical | end window | q/p slope | dilatancy |", "|---|---|---|---|---|---|---|"]
    for p in pairs:
        for label in ("cut", "end"):
            s = p[label]
            lines.append(f"| {p['run']} | {s['x_end']:.3f} | {'yes' if s['critical_reached'] else 'no'} | "
                         f"{number(s['critical_friction_deg'])} | {number(s['end_friction_deg'])} | "
                         f"{number(s['ratio_slope'], 3)} | {number(s['end_dilatancy_deg'])} |")
    lines += ["", "| shape | sigma_3 (kPa) | particles | seeds | reached at the cut | reached at the end | "
              "end-window change (end - cut, 95 %) |", "|---|---|---|---|---|---|---|"]
    for c in summary:
        ch = c["end_angle_change_deg"]
        lines.append(f"| {c['shape']} | {c['confining_stress_pa'] / 1e3:g} | {c['particles']} | {c['seeds']} | "
                     f"{c['reached_at_cut']} | {c['reached_at_end']} | {number(ch['mean'])} +- {number(ch['half_width'])} |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m analysis.strain_length", description=__doc__.splitlines()[0])
    ap.add_argument("runs_dir", help="a folder of run folders (results/studies/<table>/runs or $RUNS_ROOT/<scene>/<table>)")
    ap.add_argument("--out", required=True)
    ap.add_argument("--cut", type=float, default=CUT, help=f"the shorter loading's end, in x (default {CUT:g})")
    a = ap.parse_args(argv)
    if not a.cut > 0:
        ap.error(f"--cut {a.cut}: give a positive strain (or displacement over the box length)")
    loaded, failures = runs.load_each(a.runs_dir)
    pairs = [p for p in (paired(r, a.cut) for r in loaded if r["summary"]["status"] == "done") if p]
    if not pairs:
        print(f"strain_length: no finished run under {a.runs_dir} goes past x = {a.cut:g}; nothing written")
        return 1 if failures else 0
    summary = cells(pairs)
    out = Path(a.out)
    records.write_json(out / "strain_length.json", {"cut": a.cut, "runs": pairs, "cells": summary})
    records.write_text(out / "strain_length.md", f"# Loading length of {Path(a.runs_dir).parent.name}\n\n"
                       + markdown(pairs, summary, a.cut))
    records.write_json(out / "strain_length_provenance.json", records.provenance(
        [Path(a.runs_dir) / p["run"] / "summary.json" for p in pairs], {"runs_dir": a.runs_dir, "cut": a.cut}))
    print(f"strain_length: {len(pairs)} runs judged at x = {a.cut:g} and at their end -> {out / 'strain_length.md'}")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
