"""Error against run time of the convergence study (``yade_cases/convergence.py``), from its run
folders only: ``python -m analysis.numerics RUNS/convergence --out results/numerics``.

For every case (``cases.csv``: knob, setting, seed, whether it is the knob's reference) the
headline outputs are read: peak and critical-state friction angles and dilation angle
(``summary.json``), a_c and the SFF residual (exact form minus the contacts' q/p) at the peak
(``analysis.json``, made here by :mod:`analysis.analyze` when missing), the energy balance error
(``summary.json``, when the run tracked it; its error is its own size) and the wall time
(``history.csv``). Per knob and
setting: ``error`` = |mean over seeds - the reference's mean|, ``error_std`` = the standard deviation
over the seeds at that setting (sample-to-sample scatter), ``reference_std`` = the reference's own scatter, and
``wall_seconds`` = the mean wall time. Writes ``error_vs_runtime.csv``, ``fig_error_vs_runtime.png``
(error against wall time, one curve per knob, log axes), ``recommended.json`` (per knob the
cheapest setting whose error is within :data:`TOLERANCE`, or within the seeds' scatter where that
is larger, for every output) and ``provenance.json``.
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

from . import analyze, runs

#: Largest error accepted for a recommended setting, per output (units of the output).
TOLERANCE = {"peak_friction_deg": 0.5, "critical_friction_deg": 0.5, "dilation_deg": 1.0, "a_c_at_peak": 0.01,
             "sff_residual_at_peak": 0.01, "energy_balance_error": 0.02}
OUTPUTS = list(TOLERANCE)


def outputs(folder: Path) -> dict:
    """The headline outputs of one case folder (NaN where the run did not produce them)."""
    run = runs.load(folder)
    s = run["summary"]
    if s.get("status") != "done":
        return {k: np.nan for k in OUTPUTS} | {"wall_seconds": np.nan, "status": s.get("status", "")}
    if not (folder / "analysis.json").is_file():
        rows, summ = analyze.analyze_run(folder)
        records.write_csv(folder / "analysis.csv", rows)
        records.write_json(folder / "analysis.json", summ)
    a = json.loads((folder / "analysis.json").read_text())
    peak = a["at_peak"]
    return {"peak_friction_deg": s["peak_friction_deg"], "critical_friction_deg": s["critical_friction_deg"],
            "dilation_deg": s["dilation_deg"], "a_c_at_peak": peak["a_c"],
            "sff_residual_at_peak": peak["sff_exact"] - peak["stress_ratio_contacts"],
            "energy_balance_error": s.get("energy_balance_error", np.nan),
            "wall_seconds": float(run["history"]["wall_seconds"][-1]), "status": "done"}


def table(root: Path) -> list[dict]:
    """Rows of ``error_vs_runtime.csv`` (columns of the module docstring)."""
    with open(root / "cases.csv", newline="") as f:
        cases = list(csv.DictReader(f))
    got = {}
    for c in cases:
        folder = root / "cases" / c["description"]
        got[c["description"]] = outputs(folder) if (folder / "summary.json").is_file() else None
    rows = []
    for knob in dict.fromkeys(c["knob"] for c in cases):
        mine = [c for c in cases if c["knob"] == knob]
        ref = [got[c["description"]] for c in mine if c["reference"] == "True" and got[c["description"]]]
        for setting in dict.fromkeys(c["setting"] for c in mine):
            here = [got[c["description"]] for c in mine if c["setting"] == setting and got[c["description"]]]
            for out in OUTPUTS:
                ref_v = np.array([r[out] for r in ref], float)
                v = np.array([r[out] for r in here], float)
                ok = np.isfinite(v)
                r0 = np.nanmean(ref_v) if np.isfinite(ref_v).any() else np.nan
                err = abs(np.mean(v[ok]) - r0) if ok.any() else np.nan
                if out == "energy_balance_error":  # a closure error already: its own size is the error
                    err = float(np.mean(v[ok])) if ok.any() else np.nan
                rows.append({"knob": knob, "setting": setting, "reference": any(c["reference"] == "True" and c["setting"] == setting for c in mine),
                             "output": out, "value": float(np.mean(v[ok])) if ok.any() else np.nan,
                             "error": float(err),
                             "error_std": float(np.std(v[ok])) if ok.any() else np.nan,
                             "reference_std": float(np.nanstd(ref_v)) if len(ref_v) else np.nan,
                             "wall_seconds": float(np.nanmean([r["wall_seconds"] for r in here])) if here else np.nan,
                             "n_seeds": int(ok.sum()), "failed": len(here) - int(ok.sum())})
    return rows


def noise(row: dict) -> float:
    """Two standard errors of the difference of two seed means with the reference's scatter (a
    setting's own larger scatter earns it no allowance): below it an error is sample scatter."""
    return 2 * row["reference_std"] * math.sqrt(2 / max(row["n_seeds"], 1))


def recommended(rows: list[dict]) -> dict:
    """Per knob, the cheapest setting whose every available output is within :data:`TOLERANCE`,
    or, where the seeds' scatter is larger than the tolerance, within that scatter (:func:`noise`;
    ``limited_by_scatter`` says so: more seeds or particles would be needed to resolve the
    tolerance)."""
    out = {}
    for knob in dict.fromkeys(r["knob"] for r in rows):
        options = []
        for setting in dict.fromkeys(r["setting"] for r in rows if r["knob"] == knob):
            mine = [r for r in rows if r["knob"] == knob and r["setting"] == setting]
            ok = [r for r in mine if math.isfinite(r["error"])]
            bound = {r["output"]: max(TOLERANCE[r["output"]], noise(r) if r["output"] != "energy_balance_error" else 0.0)
                     for r in ok}
            if ok and all(r["error"] <= bound[r["output"]] for r in ok) and all(r["failed"] == 0 and r["n_seeds"] for r in mine):
                scatter = any(r["error"] > TOLERANCE[r["output"]] for r in ok)
                options.append((mine[0]["wall_seconds"], setting, {r["output"]: r["error"] for r in ok}, scatter))
        if options:
            t, setting, errs, scatter = min(options, key=lambda o: o[0])
            out[knob] = {"setting": setting, "wall_seconds": t, "errors": errs, "limited_by_scatter": scatter,
                         "tolerance": TOLERANCE}
        else:
            out[knob] = {"setting": None, "why": "no setting within the tolerance or the scatter"}
    return out


def figure(rows: list[dict]):
    from .figures import plt
    fig, axes = plt.subplots(2, 3, figsize=(14, 8))
    for ax, out in zip(axes.ravel(), OUTPUTS):
        for knob in dict.fromkeys(r["knob"] for r in rows):
            pts = sorted((r["wall_seconds"], r["error"], r["error_std"]) for r in rows
                         if r["knob"] == knob and r["output"] == out and not r["reference"] and math.isfinite(r["error"]))
            if pts:
                t, e, s = map(np.array, zip(*pts))
                ax.errorbar(t, np.maximum(e, 1e-6), yerr=s, marker="o", ms=3, lw=1, capsize=2, label=knob)
        ax.axhline(TOLERANCE[out], color="k", lw=0.8, ls="--")
        ax.set(xscale="log", yscale="log", xlabel="wall time per run (s)", ylabel=f"error of {out}")
    axes[0, 0].legend(fontsize=7)
    fig.tight_layout()
    return fig


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m analysis.numerics", description=__doc__.splitlines()[0])
    ap.add_argument("root", help="RUNS/convergence (holds cases.csv and cases/)")
    ap.add_argument("--out", required=True)
    a = ap.parse_args(argv)
    root, out = Path(a.root), Path(a.out)
    rows = table(root)
    records.write_csv(out / "error_vs_runtime.csv", rows)
    records.write_json(out / "recommended.json", recommended(rows))
    records.write_figure(out / "fig_error_vs_runtime.png", figure(rows), "analysis/numerics.py")
    inputs = [root / "cases.csv", *sorted((root / "cases").glob("*/summary.json"))]
    records.write_json(out / "provenance.json", records.provenance(inputs, {"root": str(root), "tolerance": TOLERANCE}))
    print(f"[numerics] {len(rows)} rows -> {out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
