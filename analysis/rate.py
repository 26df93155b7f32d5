"""Equal accuracy for less loading time: the friction angles extrapolated to I -> 0 from two loading
rates on one prepared sample, against the slowest loading (``scripts/convergence-study --rate``).

At small inertial numbers the mobilised friction grows linearly with I (mu(I) = mu_0 + b I; GDR
MiDi 2004, da Cruz et al. 2005), and so, to first order, does the friction angle. Two runs of one
prepared sample at I_1 < I_2 give

    phi_0 = phi(I_1) - I_1 (phi(I_2) - phi(I_1)) / (I_2 - I_1),

the straight line through the two runs taken to I = 0. Each method (a single rate, or a pair
extrapolated) is scored by its bias against the reference run (the slowest loading) of the same
sample, over every (shape, seed): the mean bias with its 95 % t-interval, for the peak angle, the
critical-state angle (samples whose runs reach the critical state of :mod:`analysis.strength`)
and the end-window angle (reported). A method is adopted only when that whole interval lies within
the tolerance (0.5 degrees) for the peak and the critical angle; of those, the cheapest in
loading time (sum of 1 / I over its runs).

Two inputs: a ``--rate`` study folder of ``scripts/convergence-study`` (``cases.csv`` and
``biaxial/cases/*/``: 200 particles, :func:`read_cases`), or, with ``--runs``, collected study run folders
(``results/studies/<table>/runs``) whose lines differ only in their inertial number
(``rate_2d.table`` beside ``size_2d.table``'s n = 1600 discs, :func:`cases_of`). A sample is then
(shape, confining stress, particles, seed), and its runs must start from one prepared sample (the
same porosity before loading), else the comparison would not be paired and the study refuses it.
"""
from __future__ import annotations

import argparse
import csv
import json
import math
import sys
from pathlib import Path

import numpy as np

from shapes import records

from . import intervals, runs, strength
from .numerics import cases_folder

__all__ = ["extrapolate", "methods", "score", "cases_of", "main", "TOLERANCE", "OUTPUTS"]

TOLERANCE = 0.5  # degrees, for both angles
OUTPUTS = ("peak_friction_deg", "critical_friction_deg", "end_friction_deg")
#: The outputs a method must get within the tolerance to be adopted; the end-window angle (the
#: last window of the criterion each run was judged under, critical or not) is reported beside
#: them. A sample whose runs do not both reach the critical state
#: (:func:`analysis.strength.critical_state`) gives no critical bias.
ADOPT_ON = ("peak_friction_deg", "critical_friction_deg")


def extrapolate(i1: float, phi1, i2: float, phi2):
    """The line through (i1, phi1) and (i2, phi2) at I = 0 (degrees; arrays broadcast)."""
    phi1, phi2 = np.asarray(phi1, float), np.asarray(phi2, float)
    return phi1 - i1 * (phi2 - phi1) / (i2 - i1)


def methods(rates) -> dict[str, tuple]:
    """Every method the series allows: each rate but the slowest alone, and each pair
    extrapolated; name -> the rates it runs."""
    rates = sorted(rates)
    out = {f"I={r:g}": (r,) for r in rates[1:]}
    for a in range(1, len(rates)):
        for b in range(a + 1, len(rates)):
            out[f"extrapolated {rates[a]:g},{rates[b]:g}"] = (rates[a], rates[b])
    return out


def estimate(values: dict[float, float], rates: tuple) -> float:
    """A method's value of one output from one sample's runs (rate -> angle)."""
    if len(rates) == 1:
        return values[rates[0]]
    return float(extrapolate(rates[0], values[rates[0]], rates[1], values[rates[1]]))


def score(biases) -> dict:
    """Mean bias, its sd, the 95 % t-interval's half-width, n, and whether the interval is within
    +- :data:`TOLERANCE`."""
    ci = intervals.mean_interval(biases)
    mean, half = ci["mean"], ci["half_width"]
    return {"mean_bias": mean, "sd": ci["sd"], "ci95_half_width": half, "n": ci["n"],
            "within_tolerance": bool(abs(mean) + half <= TOLERANCE)}


def study(cases: list[dict]) -> tuple[list[dict], dict]:
    """Rows (sample, method, output, value, bias) and the per-method scores, from ``cases``
    (dicts with shape, seed, inertial and the two angles)."""
    rates = sorted({c["inertial"] for c in cases})
    ref = rates[0]
    by_sample: dict[tuple, dict] = {}
    for c in cases:
        by_sample.setdefault((c["shape"], c["seed"]), {})[c["inertial"]] = c
    complete = {k: v for k, v in by_sample.items() if set(v) == set(rates)}
    rows, scores = [], {}
    for name, runs in methods(rates).items():
        cost = sum(ref / r for r in runs)  # loading time relative to one run at the reference rate
        scores[name] = {"rates": list(runs), "loading_time_over_reference": cost}
        for out in OUTPUTS:
            biases = []
            for (shape, seed), v in sorted(complete.items()):
                vals = {r: v[r][out] for r in rates}
                est = estimate(vals, runs)
                biases.append(est - vals[ref])
                rows.append({"shape": shape, "seed": seed, "method": name, "output": out, "value": est,
                             "reference": vals[ref], "bias": est - vals[ref]})
            scores[name][out] = score(biases)
        scores[name]["adopted_if_cheapest"] = all(scores[name][o]["within_tolerance"] for o in ADOPT_ON)
    passing = [m for m in scores if scores[m]["adopted_if_cheapest"]]
    best = min(passing, key=lambda m: scores[m]["loading_time_over_reference"]) if passing else None
    summary = {"reference_inertial": ref, "tolerance_deg": TOLERANCE, "samples": len(complete),
               "incomplete_samples": sorted(f"{s}_s{k}" for s, k in set(by_sample) - set(complete)),
               "methods": scores, "adopted": best,
               "adopted_rates": scores[best]["rates"] if best else [ref]}
    return rows, summary


def figure(cases: list[dict], summary: dict):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, len(OUTPUTS), figsize=(5 * len(OUTPUTS), 4), sharex=True)
    for ax, out in zip(axes, OUTPUTS):
        for (shape, seed) in sorted({(c["shape"], c["seed"]) for c in cases}):
            pts = sorted((c["inertial"], c[out]) for c in cases if (c["shape"], c["seed"]) == (shape, seed))
            i, p = np.array(pts, float).T
            line, = ax.plot(i, p, "o-", ms=3, lw=1, color="C0" if shape == sorted({c["shape"] for c in cases})[0] else "C1",
                            label=f"{shape}" if seed == 1 else None)
            if summary["adopted"] and len(summary["adopted_rates"]) == 2 and set(summary["adopted_rates"]) <= set(i):
                a, b = summary["adopted_rates"]  # a sample short of one of them (incomplete) has no line
                pa, pb = p[list(i).index(a)], p[list(i).index(b)]
                ax.plot([0, b], [extrapolate(a, pa, b, pb), pb], ":", color=line.get_color(), lw=0.8)
        ax.set_xlabel("inertial number I")
        ax.set_ylabel(out.replace("_", " "))
        ax.set_xlim(left=0)
    axes[0].legend(fontsize=8)
    fig.suptitle(f"friction angle against loading rate, one prepared sample per (shape, seed); "
                 f"adopted: {summary['adopted'] or 'none (slowest rate)'}", fontsize=9)
    fig.tight_layout()
    return fig


def _case(run: dict, shape: str, seed: int, inertial: float) -> dict:
    """One finished run as a case, judged from its history by :func:`analysis.strength.summarise_history`
    (the current criterion, and the volume from the ``volume`` column, whatever the scene's version)."""
    st = strength.summarise_history(run["history"], runs.kind(run), **runs.criterion(run))
    return {"shape": shape, "seed": seed, "inertial": inertial, **{k: float(st[k]) for k in OUTPUTS},
            "critical_reached": bool(st["critical_reached"]), "x_end": float(run["history"]["x"][-1]),
            "wall_seconds": float(run["history"]["wall_seconds"][-1])}


def read_cases(root: Path) -> list[dict]:
    """The finished cases of a ``--rate`` study folder (``cases.csv`` and ``biaxial/cases/*/``)."""
    with open(root / "cases.csv", newline="") as f:
        listed = list(csv.DictReader(f))
    out = []
    for c in listed:
        folder = cases_folder(root) / c["description"]
        p = folder / "summary.json"
        s = json.loads(p.read_text()) if p.is_file() else {}
        if s.get("status") == "done":
            out.append(_case(runs.load(folder), c["shape"], int(c["seed"]), float(c["setting"])))
    return out


def _sample(run: dict) -> tuple[str, int, float]:
    """A study run's sample name (``<shape>_<kPa>kPa_n<particles>``), seed and inertial number."""
    shape, stress, n, inertial = runs.cell(run)
    return f"{shape}_{stress / 1e3:g}kPa_n{n}", int(runs.describe(run)["seed"]), inertial


def cases_of(loaded: list[dict], particles: int | None = None, rates=None) -> list[dict]:
    """Collected study runs (:func:`analysis.runs.load`) as cases: the finished ones (of ``particles``
    and at ``rates`` when given) of the cells (shape, stress, particles) in which some sample ran at two rates or
    more (another size or shape of the series is no comparison; a sample of such a cell short of a
    rate stays, and :func:`study` lists it as incomplete), each sample named
    ``<shape>_<kPa>kPa_n<particles>`` with its seed.

    Raises
    ------
    analysis.runs.RunError
        When a run did not record its inertial number or its porosity before loading, when two
        runs of one sample and rate are given, or when the runs of one sample did not start from
        one prepared sample (their ``porosity0`` differs): the comparison would not be paired.
    """
    out, first = [], {}
    for run in loaded:
        if run["summary"].get("status") != "done" or particles not in (None, runs.cell(run)[2]):
            continue
        sample, seed, inertial = _sample(run)
        if rates is not None and not any(math.isclose(inertial, r, rel_tol=1e-9) for r in rates):
            continue
        porosity = float(run["summary"].get("porosity0", math.nan))
        if not (inertial > 0 and math.isfinite(porosity)):
            raise runs.RunError(f"{run['name']}: no inertial number ({inertial:g}) or porosity before loading "
                                f"({porosity:g}) recorded; rerun its table line")
        name, p0, seen = first.setdefault((sample, seed), (run["name"], porosity, set()))
        if inertial in seen:
            raise runs.RunError(f"{run['name']} and {name}: one sample ({sample}, seed {seed}) at I = {inertial:g} "
                                "twice; give each rate's runs once")
        if not abs(porosity - p0) <= 1e-9 * abs(p0):
            raise runs.RunError(f"{run['name']} (porosity {porosity!r} before loading) and {name} ({p0!r}): not one "
                                "prepared sample, so the rates are not paired; run both lines with the same "
                                "preparation parameters (table columns) and seed")
        seen.add(inertial)
        out.append(_case(run, sample, seed, inertial))
    compared = {sample for (sample, _), (_, _, seen) in first.items() if len(seen) > 1}
    return [c for c in out if c["shape"] in compared]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m analysis.rate", description=__doc__.splitlines()[0])
    ap.add_argument("root", nargs="?", help="RUNS/convergence_rate (holds cases.csv and cases/)")
    ap.add_argument("--runs", nargs="+", metavar="RUNS",
                    help="instead of ROOT: collected study run folders whose lines differ in their inertial number "
                         "(e.g. results/studies/size_2d/runs results/studies/rate_2d/runs)")
    ap.add_argument("--particles", type=int, help="with --runs: only the runs of this size")
    ap.add_argument("--rates", type=float, nargs="+", metavar="I",
                    help="with --runs: only the runs at these inertial numbers (the slowest of them the reference; "
                         "e.g. two rates on every seed while a third is run on some)")
    ap.add_argument("--out", required=True)
    a = ap.parse_args(argv)
    if (a.root is None) == (a.runs is None):
        ap.error("give either ROOT (a --rate study folder) or --runs FOLDER [FOLDER ...]")
    if (a.particles is not None or a.rates) and not a.runs:
        ap.error("--particles and --rates select among --runs' folders; give --runs")
    out = Path(a.out)
    if a.runs:
        try:
            loaded = {Path(f) / r["name"]: r for f in a.runs for r in runs.load_each(f)[0]}
            cases = cases_of(list(loaded.values()), a.particles, a.rates)
        except runs.RunError as err:
            print(f"[rate] {err}", file=sys.stderr)
            return 2
        used = {(c["shape"], c["seed"], c["inertial"]) for c in cases}
        inputs = [folder / x for folder, r in loaded.items() if _sample(r) in used
                  for x in ("params.json", "summary.json", "history.csv")]
        source = " ".join(records.portable_path(f) for f in a.runs)
        params = {"runs": [records.portable_path(f) for f in a.runs], "particles": a.particles, "rates": a.rates}
    else:
        root = Path(a.root)
        cases, source, params = read_cases(root), records.portable_path(root), {}
        inputs = [root / "cases.csv", *sorted(cases_folder(root).glob("*/summary.json"))]
    if len({c["inertial"] for c in cases}) < 2:
        print(f"[rate] {source}: finished runs at fewer than two rates; nothing to compare", file=sys.stderr)
        return 1
    rows, summary = study(cases)
    fig = figure(cases, summary)  # before any output: a failure leaves the folder as it was
    records.write_csv(out / "rate_cases.csv", cases)
    records.write_csv(out / "rate.csv", rows)
    records.write_json(out / "rate.json", summary)
    records.write_figure(out / "fig_rate.png", fig, "analysis/rate.py")
    records.write_json(out / "provenance.json", records.provenance(inputs, {"tolerance_deg": TOLERANCE, **params}))
    print(f"[rate] adopted: {summary['adopted']}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
