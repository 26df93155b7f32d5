"""Sample-size convergence of the friction angles: per size the mean over seeds with its 95 %
interval, the change to the next size, and the extrapolation in N^(-1/d), 1 / sqrt(N) in 2D (no YADE).

A study size is *converged* (:func:`study_size`) at the smallest N whose peak and critical
angles move by less than their tolerances (0.5 and 1 degree) to the next size, with the whole 95 %
interval of that move inside the tolerance; *provisional* when only the mean move is inside.
Independently, the means are fitted by weighted least squares to phi(N) = phi_inf + c N^(-1/d)
(:func:`extrapolate`; the boundary layer of a walled sample is a share ~ N^(-1/d) of it: 1 / sqrt(N)
in 2D), whose phi_inf carries its 95 % interval: t with the Welch-Satterthwaite degrees of
freedom of the seeds' variances (as the steps' intervals), the variance scaled up by the line's
chi2 per degree of freedom where that exceeds 1 (the means scatter about the line more than the
seeds allow). Coverage on constructed series of three sizes, three seeds, constant or falling
scatter: within 0.92-0.99 over 400 trials (``pytest tests/test_size.py -k three_sizes``).

``python -m analysis.size RUNS [RUNS ...] --out DIR`` applies it to folders of run folders (a size
series, e.g. ``results/studies/size_2d/runs``; or the sizes of one scene spread over several studies,
such as the periodic cell's 800 and 1600 in ``walls_vs_periodic`` and its 2000 in
``seed2_paper_periodic_biaxial``: runs of two scenes, or two runs of one name, are refused), per cell
(shape x confining stress): ``size.csv`` (the per-size intervals and the steps), ``size.json`` (per
cell its scene, verdicts and extrapolations), ``size.md`` and ``fig_size.png`` (each angle against
N^(-1/d) with its interval and the fitted line). A critical angle counts only from runs that
reached the critical state; the end window's angle (the mean over every run's last criterion
window, never called critical) is reported beside the two, outside the verdict.
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

from shapes import records

from . import intervals, runs
from .intervals import number

__all__ = ["TOLERANCE", "by_size", "steps", "step_verdict", "extrapolate", "study_size", "rows_of", "label", "load_series", "main"]

#: Largest change to the next size for a converged size (degrees): the angles the verdict is on.
TOLERANCE = {"peak_friction_deg": 0.5, "critical_friction_deg": 1.0}
#: Shown beside them, outside the verdict: the mean over the last criterion window of every run
#: (reached the critical state or not), with the critical angle's tolerance.
END_TOLERANCE = {"end_friction_deg": 1.0}
#: Every output a size series reports.
OUTPUTS = (*TOLERANCE, *END_TOLERANCE)


def by_size(rows: list[dict], output: str) -> list[dict]:
    """Per sample size, the seeds' mean of ``output`` with its interval.

    Parameters
    ----------
    rows : list of dict
        One per run: ``n`` (particles) and ``output`` (degrees; NaN where not measured, e.g. a
        critical state not reached; a row without it counts as NaN).
    output : str
        The column to summarise.

    Returns
    -------
    list of dict
        Sorted by size: ``particles`` and :func:`analysis.intervals.mean_interval`'s keys
        (``n`` there is the number of seeds with a finite value).
    """
    sizes = sorted({int(r["n"]) for r in rows})
    return [{"particles": n, **intervals.mean_interval([float(r.get(output, math.nan)) for r in rows if int(r["n"]) == n])}
            for n in sizes]


def _variance_of_mean(c: dict) -> float:
    return c["sd"] ** 2 / c["n"] if c["n"] > 1 and math.isfinite(c["sd"]) else math.inf


def steps(cells: list[dict]) -> list[dict]:
    """The change of the mean from each size to the next, with the 95 % interval of a difference
    of two independent means (Welch's degrees of freedom).

    Parameters
    ----------
    cells : list of dict
        :func:`by_size` output.

    Returns
    -------
    list of dict
        ``particles``, ``particles_next``, ``change`` (next minus this, degrees) and its
        ``half_width`` (degrees; infinite with fewer than two seeds on a side).
    """
    out = []
    for a, b in zip(cells, cells[1:]):
        hw = intervals.welch_half_width(_variance_of_mean(a), a["n"], _variance_of_mean(b), b["n"])
        out.append({"particles": a["particles"], "particles_next": b["particles"], "change": b["mean"] - a["mean"],
                    "half_width": hw})
    return out


def extrapolate(cells: list[dict], dim: int = 2) -> dict:
    """Weighted least squares of the means on N^(-1/dim): phi_inf (the intercept) and c.

    Parameters
    ----------
    cells : list of dict
        :func:`by_size` output (at least three sizes with a finite mean and a spread).
    dim : int
        2 or 3: the boundary layer's share of a sample of N particles goes as N^(-1/dim)
        (1 / sqrt(N) in 2D).

    Returns
    -------
    dict
        ``phi_inf``, ``phi_inf_half_width`` (95 %, degrees), ``slope`` (degrees x particles^(1/dim)),
        ``sizes`` used, ``dof`` (the interval's degrees of freedom) and ``misfit`` (chi2 per degree of
        freedom of the line: above 1 it scales the variance up); NaN values with fewer than three sizes.
    """
    ok = [c for c in cells if math.isfinite(c["mean"]) and 0 < _variance_of_mean(c) < math.inf]
    if len(ok) < 3:
        return {"phi_inf": math.nan, "phi_inf_half_width": math.nan, "slope": math.nan, "sizes": len(ok),
                "dof": math.nan, "misfit": math.nan}
    x = np.array([c["particles"] ** (-1 / dim) for c in ok])
    y = np.array([c["mean"] for c in ok])
    w = np.array([1 / _variance_of_mean(c) for c in ok])
    a = np.column_stack([np.ones_like(x), x])
    cov = np.linalg.inv(a.T @ (w[:, None] * a))
    coef = cov @ (a.T @ (w * y))
    chi2 = float(np.sum(w * (y - a @ coef) ** 2)) / (len(ok) - 2)
    # phi_inf = sum_i l_i mean_i: its variance sum_i l_i^2 v_i (= cov[0, 0]) with the Welch-Satterthwaite
    # degrees of freedom of the sizes' variances of the mean, times the residuals' scale where the
    # line misses the means by more than the seeds' scatter (chi2 per dof > 1; continuous in the data)
    v, seeds = 1 / w, np.array([c["n"] for c in ok], float)
    terms = (cov @ (a.T * w))[0] ** 2 * v
    dof = float(terms.sum() ** 2 / np.sum(terms ** 2 / (seeds - 1)))
    var = float(terms.sum()) * max(chi2, 1.0)
    return {"phi_inf": float(coef[0]), "phi_inf_half_width": intervals.t_quantile(dof) * math.sqrt(var),
            "slope": float(coef[1]), "sizes": len(ok), "dof": dof, "misfit": chi2}


def step_verdict(step: dict, tolerance: float) -> str:
    """A size step against its tolerance (degrees): ``within`` (the whole 95 % interval of the change
    inside it), ``provisional`` (the mean change alone) or ``outside``. ``step``: a :func:`steps` row."""
    if abs(step["change"]) + step["half_width"] <= tolerance:
        return "within"
    return "provisional" if abs(step["change"]) <= tolerance else "outside"


def study_size(rows: list[dict], outputs=OUTPUTS, tolerance: dict | None = None, dim: int = 2) -> dict:
    """The size verdict for each output and for all together.

    Parameters
    ----------
    rows : list of dict
        One per run: ``n`` (particles) and each output (degrees).
    outputs : sequence of str
        Keys of :data:`TOLERANCE` and :data:`END_TOLERANCE`.
    tolerance : dict, optional
        Output -> its tolerance (degrees), replacing :data:`TOLERANCE`'s (e.g. 1 degree on the peak
        for a direct-shear box series).
    dim : int
        The extrapolation's dimension (:func:`extrapolate`).

    Returns
    -------
    dict
        Per output: ``cells`` (:func:`by_size`), ``steps``, ``extrapolation``, ``tolerance_deg``,
        ``converged_at`` (the smallest size whose step to the next lies within the tolerance with
        its whole interval, else None) and ``provisional_at`` (the mean step alone); and
        ``converged_at`` for the verdict's outputs together (those of :data:`TOLERANCE` asked;
        None unless each has one).
    """
    out = {}
    for o in outputs:
        cells = by_size(rows, o)
        st = steps(cells)
        tol = {**TOLERANCE, **END_TOLERANCE, **(tolerance or {})}[o]
        out[o] = {"cells": cells, "steps": st, "extrapolation": extrapolate(cells, dim), "tolerance_deg": tol,
                  "converged_at": next((s["particles"] for s in st if step_verdict(s, tol) == "within"), None),
                  "provisional_at": next((s["particles"] for s in st if step_verdict(s, tol) != "outside"), None)}
    sizes = [out[o]["converged_at"] for o in outputs if o in TOLERANCE]
    out["converged_at"] = max(sizes) if all(s is not None for s in sizes) else None
    return out


LABELS = {"peak_friction_deg": "peak", "critical_friction_deg": "critical state",
          "end_friction_deg": "end window (not critical)"}


def rows_of(table: list[dict]) -> dict[tuple, list[dict]]:
    """The finished runs of a size series as :func:`study_size` rows, per (shape, confining stress,
    inertial number): runs of one shape and stress at two loading rates are two series (a table of
    rates, such as ``rate_2d``, gives one size per cell), never one cell of twice the seeds.

    Parameters
    ----------
    table : list of dict
        Runs (:func:`analysis.runs.load`).

    Returns
    -------
    dict
        (shape, stress in Pa, inertial number: -1 where the run did not record it) -> rows with ``n`` (the run's particles), ``dim`` (3 for direct
        shear, the biaxial run's ``dim``), the peak angle, the critical (direct shear: residual)
        angle (NaN unless the run reached it) and the end window's angle, in degrees.
    """
    out: dict[tuple, list[dict]] = {}
    for r in table:
        s = r["summary"]
        if s.get("status") != "done":
            continue
        d = runs.describe(r)
        out.setdefault((d["shape"], float(d["confining_stress_pa"]), runs.cell(r)[3]), []).append(
            {"n": int(s.get("n_particles") or r["params"]["n"]), "peak_friction_deg": float(s["peak_friction_deg"]),
             "dim": 3 if d["kind"] == "shear" else int(r["params"].get("dim", 2)),
             "critical_friction_deg": float(s["critical_friction_deg"]) if s.get("critical_reached") else math.nan,
             "end_friction_deg": float(s.get("end_friction_deg", math.nan))})
    return out


def verdict(res: dict) -> str:
    """A cell's study-size verdict in words: the converged size, ``not converged``, or ``one size``
    when the series has no second size to step to (a one-size table: nothing judged)."""
    if len(res["peak_friction_deg"]["cells"]) < 2:
        return "one size (no step judged)"
    return str(res["converged_at"]) if res["converged_at"] else "not converged"


def at_infinity(res: dict) -> str:
    """A cell's extrapolations in words, ``at N -> infinity (N^(-1/d) fit) peak 24.9 +- 0.8, ...``,
    over the angles whose fit has three sizes or more; empty when none has."""
    parts = [f"{LABELS[o]} {intervals.pm(e['phi_inf'], e['phi_inf_half_width'])}" for o in OUTPUTS
             if o in res and math.isfinite((e := res[o]["extrapolation"])["phi_inf"])]
    return f"at N -> infinity (N^(-1/d) fit) {', '.join(parts)}" if parts else ""


def label(key: tuple) -> str:
    """A series' cell in words: ``seed2_rhombus at 1600 kPa, I = 0.0002`` (the rate left out where
    the runs did not record it)."""
    shape, stress, inertial = key
    return f"{shape} at {stress / 1e3:g} kPa" + (f", I = {inertial:g}" if inertial > 0 else "")


def markdown(results: dict) -> str:
    """Per cell and angle: the size steps with their intervals, the verdict and phi_inf."""
    out = []
    for key, res in results.items():
        out += [f"## {label(key)}", "",
                f"Study size (both angles within tolerance with their intervals): {verdict(res)}", "",
                "| angle | N -> next | change (deg) | 95 % half-width | tolerance | phi_inf (N^(-1/d) fit) |", "|---|---|---|---|---|---|"]
        for o in OUTPUTS:
            r, e = res[o], res[o]["extrapolation"]
            ext = f"{number(e['phi_inf'])} +- {number(e['phi_inf_half_width'])} ({e['sizes']} sizes)"
            for st in r["steps"] or [{"particles": "-", "particles_next": "-", "change": math.nan, "half_width": math.nan}]:
                out.append(f"| {LABELS[o]} | {st['particles']} -> {st['particles_next']} | {number(st['change'])} | "
                           f"{number(st['half_width'])} | {r['tolerance_deg']:g} | {ext} |")
            out.append(f"| {LABELS[o]} | converged at | {r['converged_at'] or '-'} | provisional at | "
                       f"{r['provisional_at'] or '-'} | |")
        out.append("")
    return "\n".join(out)


def figure(results: dict, dims: dict):
    """Each angle against N^(-1/d): the seeds' mean +- 95 % interval per size and the fitted line
    (``dims``: cell -> d)."""
    from analysis.figures import distinct_colours, plt  # matplotlib only where a figure is drawn
    fig, axes = plt.subplots(1, len(OUTPUTS), figsize=(5.5 * len(OUTPUTS), 4.2), squeeze=False)
    colours = distinct_colours(len(results))
    for ax, o in zip(axes[0], OUTPUTS):
        for k, (key, res) in enumerate(results.items()):
            cells = [c for c in res[o]["cells"] if math.isfinite(c["mean"])]
            if not cells:
                continue
            x = np.array([c["particles"] ** (-1 / dims[key]) for c in cells])
            err = [c["half_width"] if math.isfinite(c["half_width"]) else 0.0 for c in cells]
            ax.errorbar(x, [c["mean"] for c in cells], yerr=err, fmt="o", color=colours[k], capsize=3,
                        label=label(key).replace(" at ", " "))
            e = res[o]["extrapolation"]
            if math.isfinite(e["phi_inf"]):
                xs = np.linspace(0, x.max(), 20)
                ax.plot(xs, e["phi_inf"] + e["slope"] * xs, "--", color=colours[k], lw=1)
                ax.errorbar([0], [e["phi_inf"]], yerr=[e["phi_inf_half_width"]], fmt="D", color=colours[k], capsize=3)
        ax.set(xlabel="N^(-1/d) (d = 2: 1 / sqrt(N))", ylabel=f"{LABELS[o]} friction angle (deg)", xlim=(-0.002, None),
               title=LABELS[o])
        ax.legend(fontsize=7)
    fig.suptitle("mean over the seeds +- 95 % interval per size; diamond: the fit's N -> infinity", fontsize=9)
    fig.tight_layout()
    return fig


def load_series(folders: list[str]) -> tuple[list[dict], list[dict], list[Path]]:
    """The runs of one scene's size series spread over ``folders`` (folders of run folders).

    Returns
    -------
    tuple
        The runs (:func:`analysis.runs.load`), the failures (:func:`analysis.runs.load_each`) and,
        per run, its folder.

    Raises
    ------
    analysis.runs.RunError
        The folders hold runs of more than one scene (walls and a periodic cell are two series), or
        two runs of one name (the same line collected twice); the message names them and the fix.

    Notes
    -----
    One exception to the second: where a run continues the other (its ``continues`` parameter
    names the other's ``table``: the same sample taken on to a longer loading,
    ``yade_cases/runfolder.take_over``), the continuation is kept in its place, so a series can take
    each sample at its longest loading.
    """
    loaded, failures, where = [], [], []
    for folder in folders:
        good, bad = runs.load_each(folder)
        loaded += good
        failures += bad
        where += [Path(folder) / r["name"] for r in good]
    scenes = sorted({str(r["params"].get("scene", "")) for r in loaded})
    if len(scenes) > 1:
        raise runs.RunError(f"{', '.join(folders)} hold runs of the scenes {', '.join(scenes)}: a size series is of one "
                            "scene; give the folders of one scene")
    kept: dict[str, int] = {}
    for i, r in enumerate(loaded):
        j = kept.get(r["name"])
        if j is None:
            kept[r["name"]] = i
        elif _continues(r, loaded[j]) or _continues(loaded[j], r):
            kept[r["name"]] = i if _continues(r, loaded[j]) else j
        else:
            raise runs.RunError(f"the run {r['name']} is in both {where[j].parent} and {where[i].parent} and neither "
                                "continues the other: give one of them")
    keep = sorted(kept.values())
    return [loaded[i] for i in keep], failures, [where[i] for i in keep]


def _continues(run: dict, other: dict) -> bool:
    """Whether ``run`` is ``other``'s sample taken on by another table (its ``continues``)."""
    cont = run["params"].get("continues")
    return bool(cont) and cont == other["params"].get("table")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m analysis.size", description=__doc__.splitlines()[0])
    ap.add_argument("runs_dir", nargs="+", help="folders of run folders of one scene (results/studies/<table>/runs or "
                                                "$RUNS_ROOT/<scene>/<table>)")
    ap.add_argument("--out", required=True)
    ap.add_argument("--peak-tolerance", type=float, default=TOLERANCE["peak_friction_deg"], metavar="DEG",
                    help=f"the peak angle's tolerance (default {TOLERANCE['peak_friction_deg']:g}; a direct-shear box "
                         "series asks 1)")
    a = ap.parse_args(argv)
    if not a.peak_tolerance > 0:
        ap.error(f"--peak-tolerance {a.peak_tolerance}: give a positive angle in degrees")
    tolerance = {**TOLERANCE, "peak_friction_deg": a.peak_tolerance}
    try:
        loaded, failures, where = load_series(a.runs_dir)
    except runs.RunError as err:
        print(f"size: {err}", file=sys.stderr)
        return 2
    groups = rows_of(loaded)
    if not groups:
        print(f"size: no finished run under {', '.join(a.runs_dir)}", file=sys.stderr)
        return 2
    dims = {key: rows[0]["dim"] for key, rows in groups.items()}
    results = {key: study_size(rows, tolerance=tolerance, dim=dims[key]) for key, rows in sorted(groups.items())}
    table = [{"shape": shape, "confining_stress_pa": stress, "inertial": inertial, "output": o, "particles": c["particles"],
              "seeds": c["n"], "mean": c["mean"], "sd": c["sd"], "half_width": c["half_width"]}
             for (shape, stress, inertial), res in results.items() for o in OUTPUTS for c in res[o]["cells"]]
    out = Path(a.out)
    records.write_csv(out / "size.csv", table)
    scene = str(loaded[0]["params"].get("scene", "")) if loaded else ""  # one scene (load_series)
    records.write_json(out / "size.json", [{"shape": k[0], "confining_stress_pa": k[1], "inertial": k[2], "scene": scene,
                                            **v} for k, v in results.items()])
    studies = " and ".join(Path(d).parent.name for d in a.runs_dir)
    records.write_text(out / "size.md", f"# Size convergence of {studies}\n\n"
                       "Per size the mean over the seeds; a step is the change of the mean to the next size with the "
                       "95 % Welch interval; converged where the whole interval is within the tolerance "
                       "(analysis/size.py). The end window (every run's last criterion window, reached or not) is "
                       "shown beside the verdict's two angles and never called critical.\n\n" + markdown(results))
    records.write_figure(out / "fig_size.png", figure(results, dims), "analysis/size.py")
    records.write_json(out / "size_provenance.json", records.provenance(
        [f / "summary.json" for f in where], {"runs_dir": [records.portable_path(d) for d in a.runs_dir], "tolerance_deg": tolerance}))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
