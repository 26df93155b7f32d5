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
"""
from __future__ import annotations

import argparse
import csv
import json
import sys
from pathlib import Path

import numpy as np

from shapes import records

from . import intervals, runs, strength

__all__ = ["extrapolate", "methods", "score", "main", "TOLERANCE", "OUTPUTS"]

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
            if summary["adopted"] and len(summary["adopted_rates"]) == 2:
                a, b = summary["adopted_rates"]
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


def read_cases(root: Path) -> list[dict]:
    """The finished cases of a ``--rate`` study folder (``cases.csv`` and ``cases/*/``), each judged
    from its history by :func:`analysis.strength.summarise_history` (the current criterion, and
    the volume from the ``volume`` column, whatever the scene's version)."""
    with open(root / "cases.csv", newline="") as f:
        listed = list(csv.DictReader(f))
    out = []
    for c in listed:
        folder = root / "cases" / c["description"]
        p = folder / "summary.json"
        s = json.loads(p.read_text()) if p.is_file() else {}
        if s.get("status") == "done":
            run = runs.load(folder)
            st = strength.summarise_history(run["history"], runs.kind(run), **runs.criterion(run))
            out.append({"shape": c["shape"], "seed": int(c["seed"]), "inertial": float(c["setting"]),
                        **{k: float(st[k]) for k in OUTPUTS}, "critical_reached": bool(st["critical_reached"]),
                        "x_end": float(run["history"]["x"][-1]),
                        "wall_seconds": float(run["history"]["wall_seconds"][-1])})
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m analysis.rate", description=__doc__.splitlines()[0])
    ap.add_argument("root", help="RUNS/convergence_rate (holds cases.csv and cases/)")
    ap.add_argument("--out", required=True)
    a = ap.parse_args(argv)
    root, out = Path(a.root), Path(a.out)
    cases = read_cases(root)
    if not cases:
        print(f"[rate] {root}: no finished cases", file=sys.stderr)
        return 1
    rows, summary = study(cases)
    records.write_csv(out / "rate_cases.csv", cases)
    records.write_csv(out / "rate.csv", rows)
    records.write_json(out / "rate.json", summary)
    records.write_figure(out / "fig_rate.png", figure(cases, summary), "analysis/rate.py")
    records.write_json(out / "provenance.json", records.provenance([root / "cases.csv", *sorted((root / "cases").glob("*/summary.json"))],
                                                                   {"tolerance_deg": TOLERANCE}))
    print(f"[rate] adopted: {summary['adopted']}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
