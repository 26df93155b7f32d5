"""Error against run time of the convergence study (``studies/convergence.py``), from its run
folders only: ``python -m analysis.numerics RUNS/convergence --out results/numerics``.

For every case (``cases.csv``: knob, setting, seed, whether it is the knob's reference) the
headline outputs are read: the peak and end-window friction angles and the dilation angle
(recomputed from ``history.csv`` by :func:`analysis.strength.summarise_history`, so that every run
is judged by the current critical-state criterion; the knobs' cases end at 8-15 % strain, short of
a critical state, and their end window is reported under its own name), a_c and the SFF residual (exact form minus the contacts' q/p) at the peak
(``analysis.json``, made here by :mod:`analysis.analyze` when missing), the energy balance error
(``summary.json``, when the run tracked it; its error is its own size) and the wall time
(``history.csv``). Per knob and
setting: ``error`` = |mean over seeds - the reference's mean|, ``error_std`` = the standard deviation
over the seeds at that setting (sample-to-sample scatter; in a ``paired`` study, where every setting
starts from the reference's sample of the same seed, error and error_std are the mean and the
spread of the per-seed differences), ``reference_std`` = the reference's own scatter, and
``wall_seconds`` = the mean wall time. Writes ``error_vs_runtime.csv``, ``fig_error_vs_runtime.png``
(error against wall time, one curve per knob, log axes), ``recommended.json`` (per knob the
cheapest setting whose error is within :data:`TOLERANCE`, or within the seeds' scatter where that
is larger, for every output: :func:`recommended`) and ``provenance.json``. ``--rows CSV`` remakes
the last three from a committed ``error_vs_runtime.csv`` alone.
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

from . import analyze, intervals, runs, strength

#: Largest error accepted for a recommended setting, per output (units of the output).
TOLERANCE = {"peak_friction_deg": 0.5, "end_friction_deg": 0.5, "dilation_deg": 1.0, "a_c_at_peak": 0.01,
             "sff_residual_at_peak": 0.01, "energy_balance_error": 0.02}
OUTPUTS = list(TOLERANCE)


def outputs(folder: Path) -> dict:
    """The headline outputs of one case folder (NaN where the run did not produce them).

    Parameters
    ----------
    folder : pathlib.Path
        One case's run folder.

    Returns
    -------
    dict
        :data:`OUTPUTS` (their units: degrees, dimensionless ratios), ``wall_seconds`` (s) and
        ``status``.
    """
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
    st = strength.summarise_history(run["history"], runs.kind(run), **runs.criterion(run))
    return {"peak_friction_deg": st["peak_friction_deg"], "end_friction_deg": st["end_friction_deg"],
            "dilation_deg": st["dilation_deg"], "a_c_at_peak": peak["a_c"],
            "sff_residual_at_peak": peak["sff_exact"] - peak["stress_ratio_contacts"],
            "energy_balance_error": s.get("energy_balance_error", np.nan),
            "wall_seconds": float(run["history"]["wall_seconds"][-1]), "status": "done", "sample": _sample_file(folder)}


def _sample_file(folder: Path) -> str | None:
    """The cached prepared sample a run started from (its checkpoint's record), for the paired check."""
    cp = folder / "checkpoint.json"
    return json.loads(cp.read_text()).get("state", {}).get("sample", {}).get("sample_file") if cp.is_file() else None


def cases_folder(root: Path) -> Path:
    """The run folders of a generated study (``root`` holds ``cases.table`` and ``cases.csv``; the
    convergence and stability studies run it in the biaxial scene): ``root/biaxial/cases``."""
    return records.table_runs("cases", "biaxial", root)


def table(root: Path) -> list[dict]:
    """Rows of ``error_vs_runtime.csv`` (columns of the module docstring).

    Parameters
    ----------
    root : pathlib.Path
        The study's folder (``cases.csv`` and the case folders).

    Returns
    -------
    list of dict
    """
    with open(root / "cases.csv", newline="") as f:
        cases = list(csv.DictReader(f))
    got = {}
    for c in cases:
        folder = cases_folder(root) / c["description"]
        got[c["description"]] = outputs(folder) if (folder / "summary.json").is_file() else None
    rows = []
    for knob in dict.fromkeys(c["knob"] for c in cases):
        mine = [c for c in cases if c["knob"] == knob]
        ref_knob = mine[0].get("reference_knob") or knob  # damping's reference is the loading-rate knob's
        paired = mine[0].get("paired") == "True"
        ref_cases = [c for c in cases if c["knob"] == ref_knob and c["reference"] == "True" and got[c["description"]]]
        ref = [got[c["description"]] for c in ref_cases]
        ref_by_seed = {c["seed"]: got[c["description"]] for c in ref_cases}
        for setting in dict.fromkeys(c["setting"] for c in mine):
            here_cases = [c for c in mine if c["setting"] == setting and got[c["description"]]]
            here = [got[c["description"]] for c in here_cases]
            if paired:
                _same_samples(here_cases, got, ref_by_seed)
            for out in OUTPUTS:
                ref_v = np.array([r[out] for r in ref], float)
                v = np.array([r[out] for r in here], float)
                ok = np.isfinite(v)
                if paired and out != "energy_balance_error":  # per-seed differences: the sample's scatter cancels
                    d = np.array([got[c["description"]][out] - ref_by_seed[c["seed"]][out] if c["seed"] in ref_by_seed
                                  else np.nan for c in here_cases], float)
                    ok = np.isfinite(d)
                    err = abs(float(np.mean(d[ok]))) if ok.any() else np.nan
                    spread = float(np.std(d[ok])) if ok.any() else np.nan
                else:
                    r0 = np.nanmean(ref_v) if np.isfinite(ref_v).any() else np.nan
                    err = abs(np.mean(v[ok]) - r0) if ok.any() else np.nan
                    spread = float(np.std(v[ok])) if ok.any() else np.nan
                if out == "energy_balance_error":  # a closure error already: its own size is the error
                    err = float(np.mean(v[ok])) if ok.any() else np.nan
                rows.append({"knob": knob, "setting": setting, "reference": any(c["reference"] == "True" and c["setting"] == setting for c in mine),
                             "reference_knob": ref_knob, "paired": paired,
                             "base": any(c.get("base") == "True" and c["setting"] == setting for c in mine),
                             "output": out, "value": float(np.mean(v[np.isfinite(v)])) if np.isfinite(v).any() else np.nan,
                             "error": float(err), "error_std": spread,
                             "reference_std": float(np.nanstd(ref_v)) if len(ref_v) else np.nan,
                             "wall_seconds": float(np.nanmean([r["wall_seconds"] for r in here])) if here else np.nan,
                             "n_seeds": int(ok.sum()), "failed": len(here) - int(np.isfinite(v).sum())})
    return rows


def _same_samples(cases: list[dict], got: dict, ref_by_seed: dict) -> None:
    """Paired cases must start from their seed's reference sample: raise naming those that do not."""
    bad = [c["description"] for c in cases if c["seed"] in ref_by_seed
           and got[c["description"]].get("sample") != ref_by_seed[c["seed"]].get("sample")]
    if bad:
        raise ValueError(f"paired cases {bad} did not start from their seed's reference sample (checkpoint.json "
                         "sample_file): the knob must act on the shearing only (prep_safety, prep_damping)")


def size_scale(knob: str, setting, reference) -> float:
    """Scatter of a setting relative to the reference's: sample_size scatter falls as
    1 / sqrt(particles); the other knobs are taken to leave it as it is.

    Parameters
    ----------
    knob : str
    setting, reference
        The setting and the reference setting (particles, for ``sample_size``).

    Returns
    -------
    float
        Multiplier of the reference's scatter.
    """
    return math.sqrt(float(reference) / float(setting)) if knob == "sample_size" else 1.0


def pooled_scatter(rows: list[dict]) -> dict[tuple[str, str], tuple[float, int]]:
    """Sample-to-sample scatter per (knob, output) at the reference, and its degrees of freedom:
    the standard deviation pooled over all the knob's settings, sqrt(sum n_i s_i^2 / c_i^2 /
    sum (n_i - 1)) with ``error_std`` = s_i (over n_i seeds, ddof 0) and c_i = :func:`size_scale`.
    Two seeds per setting give one degree of freedom each; the reference's own scatter alone (one
    degree of freedom) is often near zero by chance."""
    out = {}
    for knob, output in dict.fromkeys((r["knob"], r["output"]) for r in rows):
        ref = next((r["setting"] for r in rows if r["knob"] == knob and r["reference"]), None)  # sample_size only
        mine = [r for r in rows if r["knob"] == knob and r["output"] == output and r["n_seeds"] > 1
                and math.isfinite(r["error_std"]) and not (r.get("paired") and r["reference"])]
        dof = sum(r["n_seeds"] - 1 for r in mine)
        ss = sum(r["n_seeds"] * (r["error_std"] / size_scale(knob, r["setting"], ref)) ** 2 for r in mine)
        out[knob, output] = (math.sqrt(ss / dof) if dof else math.nan, dof)
    return out


def noise(sigma: float, dof: int, n: int, n_ref: int, scale: float = 1.0) -> float:
    """Half-width of the 95 % interval of the difference of two seed means (n seeds with scatter
    ``scale * sigma``, n_ref with ``sigma``; Student's t with the pooled ``dof``): an error below
    it cannot be told from sample scatter.

    Parameters
    ----------
    sigma : float
        Pooled scatter at the reference (the output's unit).
    dof : int
        Its degrees of freedom.
    n, n_ref : int
        Seeds of the setting and of the reference.
    scale : float
        :func:`size_scale` of the setting.

    Returns
    -------
    float
        The output's unit.
    """
    return intervals.t_quantile(max(dof, 1)) * sigma * math.sqrt(scale ** 2 / max(n, 1) + 1 / max(n_ref, 1))


def paired_noise(row: dict) -> float:
    """Half-width of the 95 % t-interval of a paired study's mean per-seed difference, from the
    setting's own differences (``error_std``, ddof 0, over ``n_seeds``).

    Parameters
    ----------
    row : dict
        A row of the table (``n_seeds``, ``error_std``).

    Returns
    -------
    float
        The output's unit; infinite with fewer than two seeds.
    """
    n = row["n_seeds"]
    if n < 2:
        return math.inf
    return intervals.half_width(row["error_std"] * math.sqrt(n / (n - 1)), n)  # ddof 0 -> ddof 1


def seeds_needed(sigma: float, tolerance: float, paired: bool = False) -> int:
    """Seeds per setting (and for the reference) for two standard errors of the difference,
    2 sigma sqrt(2 / n) (or 2 sigma / sqrt(n) for per-seed differences of spread sigma), to fall
    to ``tolerance``.

    Parameters
    ----------
    sigma : float
        Scatter (the output's unit).
    tolerance : float
        Same unit.
    paired : bool
        Per-seed differences (paired study) rather than two independent means.

    Returns
    -------
    int
        At least 2; 0 when ``sigma`` is not finite.
    """
    return max(2, math.ceil((1 if paired else 2) * 4 * sigma ** 2 / tolerance ** 2)) if math.isfinite(sigma) else 0


def recommended(rows: list[dict]) -> dict:
    """Per knob, the setting the studies should use, and the evidence.

    A setting's output is *within bounds* when its error is at most the tolerance
    (:data:`TOLERANCE`) or, where larger, the scatter's :func:`noise` (an error the study cannot
    tell from sample scatter; the energy balance error is an error in itself and has no such
    allowance). The recommendation is the cheapest setting whose every output is within the
    tolerance itself, or the base case's setting (the ``base`` rows) where that is cheaper or no
    cheaper setting is shown to be so: a setting that passes only because the scatter hides its
    error is not adopted. If the base setting itself is out of bounds, the cheapest more
    expensive setting within bounds is. ``limited_by_scatter`` says that some bound is the
    scatter's; ``seeds_needed`` is what would resolve the tolerance at that scatter.
    """
    sigma = pooled_scatter(rows)
    mechanical = [o for o in OUTPUTS if o != "energy_balance_error"]
    out = {}
    for knob in dict.fromkeys(r["knob"] for r in rows):
        ref_knob = next(r["reference_knob"] for r in rows if r["knob"] == knob)
        ref = next((r for r in rows if r["knob"] == ref_knob and r["reference"]), None)
        n_ref = ref["n_seeds"] if ref else 0
        options = []  # (wall seconds, setting, errors, bounds, within tolerance, is base)
        for setting in dict.fromkeys(r["setting"] for r in rows if r["knob"] == knob):
            mine = [r for r in rows if r["knob"] == knob and r["setting"] == setting]
            ok = [r for r in mine if math.isfinite(r["error"])]
            bound = {r["output"]: TOLERANCE[r["output"]] if r["output"] == "energy_balance_error" else
                     max(TOLERANCE[r["output"]], paired_noise(r) if r.get("paired") else
                         noise(*sigma[knob, r["output"]], r["n_seeds"], n_ref, size_scale(knob, setting, ref["setting"])))
                     for r in ok}
            if ok and all(r["error"] <= bound[r["output"]] for r in ok) and all(r["failed"] == 0 and r["n_seeds"] for r in mine):
                options.append((mine[0]["wall_seconds"], setting, {r["output"]: r["error"] for r in ok}, bound,
                                all(r["error"] <= TOLERANCE[r["output"]] for r in ok), bool(mine[0].get("base"))))
        base = next((r for r in rows if r["knob"] == knob and r.get("base")), None)
        base_t = base["wall_seconds"] if base else math.inf
        proven = [o for o in options if o[4] or o[5]]
        chosen = min(proven, key=lambda o: o[0]) if proven else None
        if chosen is None or (base and not chosen[5] and chosen[0] > base_t):  # the base is out of bounds
            dearer = [o for o in options if o[0] > base_t]
            chosen = min(dearer, key=lambda o: o[0]) if dearer else chosen
        scatter = {o: sigma.get((knob, o), (math.nan, 0))[0] for o in mechanical}
        common = {"base_setting": base["setting"] if base else None, "tolerance": TOLERANCE, "scatter": scatter,
                  "seeds_needed": {o: seeds_needed(scatter[o], TOLERANCE[o], bool(ref and ref.get("paired")))
                                   for o in mechanical}}
        if chosen:
            t, setting, errs, bound, _, _ = chosen
            out[knob] = {"setting": setting, "wall_seconds": t, "errors": errs, "bound": bound,
                         "limited_by_scatter": any(bound[o] > TOLERANCE[o] for o in bound), **common}
        else:
            out[knob] = {"setting": None, "why": "no setting within the tolerance or the scatter", **common}
    return out


def figure(rows: list[dict]):
    """Error against wall time of every knob's settings, one panel per output of :data:`OUTPUTS`
    (``fig_error_vs_runtime.png``); returns the matplotlib figure."""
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
    fig.suptitle("Error against a converged reference per knob (error bars: scatter over the seeds; dashed: "
                 "the tolerance; an error within the scatter is not resolved, recommended.json)", fontsize=9)
    fig.tight_layout()
    return fig


def cost_figure(cost: dict):
    """Bars of the full seed-2 study's wall time on 2 cores per time-step rule
    (``results/numerics/cost.json`` of ``scripts/cost-study``): at the study's loading rate and at
    equal accuracy (``equal_accuracy``: ours with the rate study's adopted method, YADE's examples at
    the fastest single rate within the same tolerance)."""
    from .figures import plt
    base = dict(cost["wall_hours_on_2_cores"])
    eq = cost.get("equal_accuracy", {})
    fig, ax = plt.subplots(figsize=(8, 4))
    labels = list(base) + [k for k in eq.get("wall_hours_on_2_cores", {}) if k not in base]
    x = np.arange(len(labels))
    ax.bar(x - 0.2, [base.get(k, np.nan) for k in labels], 0.4, label="each at the benchmark lines' rate (one run)")
    if eq:
        ax.bar(x + 0.2, [eq["wall_hours_on_2_cores"].get(k, np.nan) for k in labels], 0.4,
               label=f"equal accuracy ({eq['tolerance_deg']:g} deg): ours I = {eq['ours_rates']}, examples I = {eq['examples_rates']}")
        for k, xi in zip(labels, x):
            r = eq["cost_ratio_example_over_ours"].get(k)
            if r and k != "ours":
                ax.annotate(f"{r:.1f} x ours", (xi + 0.2, eq["wall_hours_on_2_cores"][k]), ha="center", fontsize=7,
                            xytext=(0, 2), textcoords="offset points")
    ax.axhline(12, color="k", ls="--", lw=0.8)
    ax.set(xticks=x, ylabel="full seed-2 study, hours on 2 cores",
           title="Price of the 40-run seed-2 study by time-step rule (dashed: 12 h)")
    ax.set_xticklabels(labels, rotation=15, fontsize=8)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def read_rows(path: Path) -> list[dict]:
    """Rows of an ``error_vs_runtime.csv`` with their numbers and flags typed again.

    Parameters
    ----------
    path : pathlib.Path
        An ``error_vs_runtime.csv``.

    Returns
    -------
    list of dict
    """
    def typed(k, v):
        if k in ("knob", "setting", "output", "reference_knob"):
            return v
        if k in ("reference", "base", "paired"):
            return v == "True"
        return int(v) if k in ("n_seeds", "failed") else float(v)
    with open(path, newline="") as f:
        return [{k: typed(k, v) for k, v in r.items()} for r in csv.DictReader(f)]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m analysis.numerics", description=__doc__.splitlines()[0])
    ap.add_argument("root", nargs="?", help="RUNS/convergence (holds cases.csv and biaxial/cases/)")
    ap.add_argument("--rows", help="instead of run folders: an error_vs_runtime.csv (remakes recommended.json "
                                   "and the figure without the runs)")
    ap.add_argument("--cost", help="instead: draw fig_cost.png from a cost.json (scripts/cost-study) into --out")
    ap.add_argument("--out", required=True)
    a = ap.parse_args(argv)
    if a.cost:
        records.write_figure(Path(a.out) / "fig_cost.png", cost_figure(json.loads(Path(a.cost).read_text())),
                             f"analysis/numerics.py --cost {a.cost}")
        return 0
    if bool(a.root) == bool(a.rows):
        ap.error("give either the runs' folder ROOT or --rows CSV")
    out = Path(a.out)
    if a.rows:
        rows, inputs, params = read_rows(Path(a.rows)), [Path(a.rows)], {"rows": a.rows}
    else:
        root = Path(a.root)
        rows = table(root)
        records.write_csv(out / "error_vs_runtime.csv", rows)
        inputs, params = [root / "cases.csv", *sorted(cases_folder(root).glob("*/summary.json"))], {"root": str(root)}
    records.write_json(out / "recommended.json", recommended(rows))
    records.write_figure(out / "fig_error_vs_runtime.png", figure(rows), "analysis/numerics.py")
    # from the CSV alone, the runs' own provenance (provenance.json) stays; this says what was remade
    name = "provenance_rederived.json" if a.rows else "provenance.json"
    records.write_json(out / name, records.provenance(inputs, params | {"tolerance": TOLERANCE}))
    print(f"[numerics] {len(rows)} rows -> {out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
