"""Localisation maps: the deviatoric strain accumulated from the peak snapshot to the last one (and
the particle rotations), the shear band detected in it with its inclination and thickness (95 %
intervals) or none, and the inclinations beside the Mohr-Coulomb (45 + phi/2) and Roscoe (45 +
psi/2) orientations of the peak friction and dilatancy angles; per cell of two runs or more, the
seeds' mean band with its 95 % t-interval and its paired differences from the two orientations
(a last row of the panel and of the data)."""
import math
import sys
import textwrap

import numpy as np

from . import localisation, snapshot
from .figures import label, main, plt
from .runs import cell, kind

#: The scenes whose studies get this figure (scripts/figures, the workflow, the README).
SCENES = ("biaxial", "periodic_biaxial", "direct_shear")


def peak_snapshot(strains: np.ndarray, peak_at: float) -> int:
    """Index of the snapshot nearest the peak (``strains``: (n,) loading variable of each snapshot)."""
    return int(np.argmin(np.abs(np.asarray(strains, float) - peak_at)))


def band_of_run(r: dict) -> tuple[dict, dict]:
    """The band between a run's peak snapshot and its last one.

    Parameters
    ----------
    r : dict
        A run of :func:`analysis.figures.load_study` (``folder``, ``params``, ``summary``, ``analysis``).

    Returns
    -------
    band : dict
        :func:`analysis.localisation.detect_band` (empty when there is no snapshot after the peak).
    data : dict
        ``x`` ((P, 3) centroids at the peak, m), ``strain`` and ``rotation`` ((P,)), ``from`` and
        ``to`` (snapshot names), ``strain_from`` / ``strain_to`` (loading variable), ``dim``,
        ``d50`` (m) and ``axial``.
    """
    names = [str(s) for s in r["analysis"]["snapshot"]]
    strains = np.asarray(r["analysis"]["strain"], float)
    k = peak_snapshot(strains, float(r["summary"]["peak_at"]))
    dim, d50 = int(r["params"].get("dim", 3)), float(r["params"]["d50"])
    axial = 1 if kind(r) == "biaxial" else 2  # the biaxial axial axis is y, direct shear's vertical z
    data = {"from": names[k], "to": names[-1], "strain_from": float(strains[k]), "strain_to": float(strains[-1]),
            "dim": dim, "d50": d50, "axial": axial}
    d0, d1 = snapshot.load(r["folder"] / names[k]), snapshot.load(r["folder"] / names[-1])
    try:
        band, field = localisation.band_between(d0, d1, dim, d50, axial)
    except ValueError as err:
        raise snapshot.SnapshotError(f"{r['folder']}: {names[k]} and {names[-1]}: {err}") from None
    data.update(field)
    return ({} if k == len(names) - 1 else band), data


def _draw_band(ax, band: dict, view: tuple[int, int], x: np.ndarray) -> None:
    """The band's mid-plane and its two faces, as traced in the plane of the map."""
    n, c, w = np.asarray(band["normal"]), np.asarray(band["centre"]), band["thickness"]
    n2 = np.array([n[view[0]], n[view[1]]]) if len(n) == 3 else n[:2]
    if np.linalg.norm(n2) < 1e-6:
        return  # the plane is the map's plane
    c2 = np.array([c[view[0]], c[view[1]]]) if len(c) == 3 else c[:2]
    scale = 1 / np.linalg.norm(n2)  # a plane's trace: its distance in the map grows by 1 / |n2|
    t = np.array([-n2[1], n2[0]]) * scale
    half = np.ptp(x[:, list(view)], axis=0).max()
    for off, style in ((0.0, "-"), (-w / 2, "--"), (w / 2, "--")):
        p = c2 + off * n2 * scale ** 2
        ax.plot(*np.column_stack([p - half * t, p + half * t]), style, color="w", lw=0.8)
    lo, hi = x[:, view[0]].min(), x[:, view[0]].max()
    ax.set_xlim(lo, hi)
    ax.set_ylim(x[:, view[1]].min(), x[:, view[1]].max())


def _short(band: dict) -> str:
    """A title's words for a field without a band: the detector's reason."""
    return band.get("reason", "no snapshot after the peak")


def _fmt(v, ci, unit="", scale=1.0, digits=0):
    return f"{v / scale:.{digits}f} [{ci[0] / scale:.{digits}f}, {ci[1] / scale:.{digits}f}]{unit}"


def seeds_means(study, results: list[dict]) -> list[dict]:
    """Per cell (:func:`analysis.runs.cell`) of two runs or more, a row of the figure's data for the
    seeds' mean band (:func:`analysis.localisation.across_seeds`): the columns of the runs' rows
    where they apply (the interval is the seeds' 95 % t-interval), the paired differences from the
    Mohr-Coulomb and Roscoe orientations with their half-widths, and in ``reason`` the same in words."""
    cells: dict[tuple, list[dict]] = {}
    for r, row in zip(study, results):
        cells.setdefault(cell(r), []).append(row)
    out = []
    for (shape, stress, n, _), g in cells.items():
        if len(g) < 2:
            continue
        col = {k: [row[k] for row in g] for k in ("inclination_deg", "thickness_over_d50", "mohr_coulomb_deg", "roscoe_deg")}
        a = localisation.across_seeds(col["inclination_deg"], col["thickness_over_d50"], col["mohr_coulomb_deg"],
                                      col["roscoe_deg"])
        inc, th, dmc, dro = a["inclination_deg"], a["thickness"], a["minus_mohr_coulomb"], a["minus_roscoe"]
        if a["bands"] < 2:  # no interval of fewer than two bands
            words = (f"no band in {a['runs']} runs" if a["bands"] == 0 else
                     f"1 band of {a['runs']} runs, inclination {inc['mean']:.1f} deg, {th['mean']:.1f} d50 (no interval)")
        else:
            words = (f"{a['bands']} bands of {a['runs']} runs, inclination {inc['mean']:.1f} +- {inc['half_width']:.1f} "
                     f"deg, {th['mean']:.1f} +- {th['half_width']:.1f} d50"
                     + (f"; minus Mohr-Coulomb {dmc['mean']:+.1f} +- {dmc['half_width']:.1f}, minus Roscoe "
                        f"{dro['mean']:+.1f} +- {dro['half_width']:.1f}" if math.isfinite(dmc["mean"]) else "")
                     + " (95 %, seeds)")
        out.append({"run": f"seeds' mean: {shape} {stress / 1e3:g} kPa n{n}", "band": a["bands"] >= 2, "reason": words,
                    "inclination_deg": inc["mean"], "inclination_low": inc["low"], "inclination_high": inc["high"],
                    "thickness_over_d50": th["mean"], "thickness_low_over_d50": th["low"],
                    "thickness_high_over_d50": th["high"], "mohr_coulomb_deg": a["mohr_coulomb_deg"],
                    "roscoe_deg": a["roscoe_deg"], "minus_mohr_coulomb_deg": dmc["mean"],
                    "minus_mohr_coulomb_half_width": dmc["half_width"], "minus_roscoe_deg": dro["mean"],
                    "minus_roscoe_half_width": dro["half_width"]})
    return out


def build(study):
    n = len(study)
    cols = min(4, n)
    nrows = 2 * math.ceil(n / cols) + 1
    fig = plt.figure(figsize=(3.2 * cols, 3.2 * nrows))
    grid = fig.add_gridspec(nrows, cols)
    rows, results = [], []
    for k, r in enumerate(study):
        band, d = band_of_run(r)
        x, e, rot, dim, d50 = d["x"], d["strain"], d["rotation"], d["dim"], d["d50"]
        view = (0, 1) if dim == 2 else (0, 2)  # 3D: the x-z plane (shear direction, height)
        i, j = 2 * (k // cols), k % cols
        ax, axr = fig.add_subplot(grid[i, j]), fig.add_subplot(grid[i + 1, j])
        sc = ax.scatter(x[:, view[0]], x[:, view[1]], c=e, s=6, cmap="viridis")
        fig.colorbar(sc, ax=ax, shrink=0.7)
        biax = kind(r) == "biaxial"
        phi, psi = float(r["summary"]["peak_friction_deg"]), float(r["summary"]["dilation_deg"])
        mc, ro = localisation.mohr_coulomb_deg(phi), localisation.roscoe_deg(psi)
        what = "inclination" if dim == 2 else "dip"
        if band.get("band"):
            _draw_band(ax, band, view, x)
            title = (f"{label(r)}: band {what} {_fmt(band['inclination_deg'], band['inclination_ci'], ' deg', digits=1)}, "
                     f"{_fmt(band['thickness'], band['thickness_ci'], ' d50', d50, 1)}")
        else:
            title = f"{label(r)}: {_short(band)}"
        if biax:
            title += f"\nMohr-Coulomb {mc:.0f}, Roscoe {ro:.0f} deg"
        ax.set_title("\n".join(textwrap.fill(part, 45) for part in title.split("\n")), fontsize=6)  # within its column
        lim = np.nanpercentile(np.abs(rot), 98) or 1e-12
        signed = dim == 2  # 3D: the rotation angle, unsigned
        sc = axr.scatter(x[:, view[0]], x[:, view[1]], c=rot, s=6, cmap="coolwarm" if signed else "magma",
                         vmin=-lim if signed else 0, vmax=lim)
        fig.colorbar(sc, ax=axr, shrink=0.7)
        axr.set_title(("rotation about z (rad)" if signed else "rotation angle (rad)")
                      + f",\n{d['from']} to {d['to']}", fontsize=6)
        for a in (ax, axr):
            a.set_aspect("equal")
            a.set_axis_off()
        ci, tci = band.get("inclination_ci", [math.nan] * 2), band.get("thickness_ci", [math.nan] * 2)
        rows.append({"run": r["name"], "from": d["from"], "to": d["to"], "strain_from": d["strain_from"],
                     "strain_to": d["strain_to"], "band": bool(band.get("band", False)),
                     "reason": band.get("reason", "no snapshot after the peak"),
                     "p_value": band.get("p_value", math.nan), "contrast": band.get("contrast", math.nan),
                     "inclination_deg": band.get("inclination_deg", math.nan), "inclination_low": ci[0],
                     "inclination_high": ci[1], "direction_deg": band.get("direction_deg", math.nan),
                     "thickness_over_d50": band.get("thickness", math.nan) / d50,
                     "thickness_low_over_d50": tci[0] / d50, "thickness_high_over_d50": tci[1] / d50,
                     "band_fraction": band.get("band_fraction", math.nan),
                     "peak_friction_deg": phi, "dilation_deg": psi,
                     "mohr_coulomb_deg": mc if biax else math.nan, "roscoe_deg": ro if biax else math.nan,
                     # this run's band against the two orientations (the seeds' mean rows give half-widths)
                     "minus_mohr_coulomb_deg": band.get("inclination_deg", math.nan) - mc if biax else math.nan,
                     "minus_mohr_coulomb_half_width": math.nan,
                     "minus_roscoe_deg": band.get("inclination_deg", math.nan) - ro if biax else math.nan,
                     "minus_roscoe_half_width": math.nan,
                     "mean_strain": float(np.nanmean(e)), "mean_abs_rotation": float(np.mean(np.abs(rot)))})
        results.append(rows[-1])
    means = seeds_means(study, results)
    rows += means
    ax = fig.add_subplot(grid[nrows - 1, :])  # the inclinations beside the two orientations
    y = np.arange(len(results))
    for yi, row in zip(y, results):
        if row["band"]:
            ax.errorbar(row["inclination_deg"], yi, xerr=[[row["inclination_deg"] - row["inclination_low"]],
                                                          [row["inclination_high"] - row["inclination_deg"]]],
                        fmt="o", color="k", ms=4, capsize=2, label="band (95 % interval)" if yi == 0 else None)
        else:
            ax.text(45, yi, "no band", fontsize=6, va="center", ha="center", color="0.4")
        ax.plot(row["mohr_coulomb_deg"], yi, "v", color="C3", label="45 + phi/2 (Mohr-Coulomb)" if yi == 0 else None)
        ax.plot(row["roscoe_deg"], yi, "^", color="C0", label="45 + psi/2 (Roscoe)" if yi == 0 else None)
    for yi, row in zip(range(len(results), len(results) + len(means)), means):
        if row["band"]:
            ax.errorbar(row["inclination_deg"], yi, xerr=[[row["inclination_deg"] - row["inclination_low"]],
                                                          [row["inclination_high"] - row["inclination_deg"]]],
                        fmt="s", color="C2", ms=5, capsize=3, label="seeds' mean (95 % t-interval)" if yi == len(results) else None)
        ax.plot(row["mohr_coulomb_deg"], yi, "v", color="C3")
        ax.plot(row["roscoe_deg"], yi, "^", color="C0")
    ax.set_yticks(range(len(results) + len(means)), [row["run"] for row in results + means], fontsize=6)
    ax.set_xlim(0, 90)
    ax.set_ylim(-0.5, len(results) + len(means) - 0.5)
    if means:
        ax.set_title("; ".join(f"{m['run']}: {m['reason']}" for m in means), fontsize=6)
    ax.set_xlabel("inclination from the plane normal to the axial axis (deg)")
    ax.legend(fontsize=6, loc="upper left")  # the bands and bounds lie at 45-90 degrees
    fig.tight_layout()
    return fig, rows


if __name__ == "__main__":
    sys.exit(main("localisation", __doc__, build, snapshots=True))
