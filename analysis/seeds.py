"""How many seeds a 95 % half-width needs at a sample size, from a size series' scatter (no YADE).

The seeds' standard deviation of a friction angle falls with the sample as 1 / sqrt(N): a sample
twice as large averages over twice as many contacts (the issue's working assumption; with three
seeds a size the series cannot test it more finely than that). So every size of a series measures
the one scatter s * sqrt(N), and the series pools them, each size's variance scaled to the target
size N* and weighted by its n - 1 degrees of freedom:

    sd(N*)^2 = sum_i (n_i - 1) s_i^2 N_i / N*  /  sum_i (n_i - 1).

The seeds a cell needs are then the smallest n with t(n - 1) sd(N*) / sqrt(n) within the target
half-width (:func:`seeds_for`): what the interval is expected to be, since its own seeds' sd is
what will set it. The pooled sd is itself uncertain (with 6 degrees of freedom its one-sided 95 %
upper bound is 1.9 times it), so the plan is a first allotment, and a cell whose measured interval
stays wider gets more seeds (the issue's rule).

``python -m analysis.seeds RUNS [RUNS ...] --at N [--at N ...] [--half-width DEG] --out DIR`` reads
size series' run folders (e.g. ``results/studies/size_2d/runs results/studies/size_3d/runs``; each
series is pooled on its own, and no cell may be in two) and writes ``seeds_plan.md``,
``seeds_plan.json`` and ``seeds_plan_provenance.json``: per cell (shape x confining stress) and
angle, the pooled sd at each size asked, its upper bound, the expected half-width of three seeds,
and the seeds for the half-width asked.
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from scipy import stats

from shapes import records

from . import intervals, runs, size
from .intervals import number

__all__ = ["pooled_sd", "seeds_for", "plan", "main"]

#: The most seeds :func:`seeds_for` looks at; beyond it the answer is "more than this".
MOST_SEEDS = 100


def pooled_sd(cells: list[dict], particles: float, level: float = 0.95) -> dict:
    """The seeds' standard deviation at ``particles``, pooled over a series' sizes as 1 / sqrt(N).

    Parameters
    ----------
    cells : list of dict
        One per size: ``particles`` (N_i), ``sd`` (the seeds' sd there, ddof 1, degrees) and ``n``
        (its seeds), as :func:`analysis.size.by_size` gives; sizes with fewer than two finite
        seeds are left out.
    particles : float
        The target size N*.
    level : float
        Level of the one-sided upper confidence bound on the pooled sd.

    Returns
    -------
    dict
        ``sd`` (degrees at N*; NaN with no size of two seeds), ``dof`` (sum of n_i - 1), ``sd_upper``
        (sd * sqrt(dof / chi2(1 - level, dof))) and ``sizes`` (the sizes pooled).
    """
    use = [c for c in cells if c["n"] >= 2 and math.isfinite(c["sd"])]
    dof = sum(c["n"] - 1 for c in use)
    if not dof:
        return {"sd": math.nan, "dof": 0, "sd_upper": math.nan, "sizes": 0}
    var = sum((c["n"] - 1) * c["sd"] ** 2 * c["particles"] / particles for c in use) / dof
    upper = math.sqrt(var * dof / stats.chi2.ppf(1 - level, dof))
    return {"sd": math.sqrt(var), "dof": dof, "sd_upper": upper, "sizes": len(use)}


def seeds_for(sd: float, half_width: float, level: float = 0.95) -> int | None:
    """The smallest number of seeds n >= 2 whose t-interval, t(n - 1) sd / sqrt(n), is within
    ``half_width`` (the unit of ``sd``); None when more than :data:`MOST_SEEDS` or ``sd`` is not
    finite."""
    if not math.isfinite(sd):
        return None
    return next((n for n in range(2, MOST_SEEDS + 1) if intervals.half_width(sd, n, level) <= half_width), None)


def plan(rows: list[dict], at: list[int], half_width: float, outputs=size.OUTPUTS) -> list[dict]:
    """Per angle and target size: the pooled sd, the expected half-width of three seeds and the
    seeds for ``half_width``.

    Parameters
    ----------
    rows : list of dict
        One cell's runs, as :func:`analysis.size.rows_of` gives them (``n`` and the angles, deg).
    at : list of int
        Target sizes (particles).
    half_width : float
        The 95 % half-width asked (degrees).
    outputs : sequence of str
        The angles planned.

    Returns
    -------
    list of dict
        ``output``, ``particles``, the :func:`pooled_sd` keys, ``three_seeds_half_width`` (deg),
        ``seeds`` and ``seeds_upper`` (for the pooled sd and for its upper bound; None beyond
        :data:`MOST_SEEDS` or where no size has two seeds, e.g. a critical state no run reached).
    """
    out = []
    for o in outputs:
        cells = size.by_size(rows, o)
        for n in at:
            p = pooled_sd(cells, n)
            out.append({"output": o, "particles": n, **p, "three_seeds_half_width": intervals.half_width(p["sd"], 3),
                        "seeds": seeds_for(p["sd"], half_width), "seeds_upper": seeds_for(p["sd_upper"], half_width)})
    return out


def _count(seeds: int | None, sd: float) -> str:
    """A seed count as the table shows it: ``-`` without a scatter, ``> 100`` beyond :data:`MOST_SEEDS`."""
    return "-" if not math.isfinite(sd) else str(seeds or f"> {MOST_SEEDS}")


def markdown(plans: dict, half_width: float, sources: list[str]) -> str:
    """The plan as a table, one row per cell, angle and target size."""
    out = ["# Seeds for a 95 % half-width", "",
           f"From the seeds' scatter in {', '.join(f'`{s}`' for s in sources)}, each series pooled over its sizes as 1 / sqrt(N) (analysis/seeds.py): per "
           f"angle and target size, the sd, its one-sided 95 % upper bound, the half-width three seeds are expected "
           f"to give, and the seeds for +-{half_width:g} degrees at the sd and at its bound.", "",
           "| shape | sigma (kPa) | I | angle | particles | sd (deg) [dof] | sd upper | 3 seeds: half-width | "
           f"seeds for +-{half_width:g} | at the upper sd |", "|---|---|---|---|---|---|---|---|---|---|"]
    for (shape, stress, inertial), rows in plans.items():
        for r in rows:
            out.append(f"| {shape} | {stress / 1e3:g} | {inertial:g} | {size.LABELS[r['output']]} | {r['particles']} | "
                       f"{number(r['sd'])} [{r['dof']}] | {number(r['sd_upper'])} | "
                       f"{number(r['three_seeds_half_width'])} | {_count(r['seeds'], r['sd'])} | "
                       f"{_count(r['seeds_upper'], r['sd_upper'])} |")
    return "\n".join(out) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m analysis.seeds", description=__doc__.splitlines()[0])
    ap.add_argument("runs_dirs", nargs="+", metavar="RUNS",
                    help="a size series' run folders (e.g. results/studies/size_2d/runs), or several folders of one "
                         "scene joined by commas as one series (analysis.size.load_series); several series each pool alone")
    ap.add_argument("--at", type=int, action="append", required=True, metavar="N",
                    help="a target size in particles (repeat for several)")
    ap.add_argument("--half-width", type=float, default=1.0, metavar="DEG",
                    help="the 95 %% half-width asked (default 1 degree: issue 13's target at 1.6 MPa)")
    ap.add_argument("--out", required=True, help="folder of seeds_plan.{md,json}")
    a = ap.parse_args(argv)
    if not a.half_width > 0 or any(n < 1 for n in a.at):
        ap.error(f"--half-width {a.half_width}, --at {a.at}: give a positive angle and positive particle counts")
    groups, summaries = {}, []
    for folder in a.runs_dirs:
        try:
            loaded, _, where = size.load_series(folder.split(","))
        except runs.RunError as err:
            print(f"seeds: {err}", file=sys.stderr)
            return 2
        series = size.rows_of(loaded)
        if not series:
            print(f"seeds: no finished run under {folder}: give a size series' run folders", file=sys.stderr)
            return 2
        if both := sorted(set(series) & set(groups)):
            print(f"seeds: {folder} holds cells {both} of an earlier series: give each cell's series once", file=sys.stderr)
            return 2
        groups.update(series)
        summaries += [f / "summary.json" for f in where]
    plans = {key: plan(rows, a.at, a.half_width) for key, rows in sorted(groups.items())}
    out, sources = Path(a.out), [",".join(records.portable_path(f) for f in d.split(",")) for d in a.runs_dirs]
    records.write_json(out / "seeds_plan.json", {"half_width_deg": a.half_width, "sources": sources, "cells": [
        {"shape": k[0], "confining_stress_pa": k[1], "inertial": k[2], "plan": v} for k, v in plans.items()]})
    records.write_text(out / "seeds_plan.md", markdown(plans, a.half_width, sources))
    records.write_json(out / "seeds_plan_provenance.json", records.provenance(
        summaries, {"runs_dirs": sources, "at": a.at, "half_width_deg": a.half_width}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
