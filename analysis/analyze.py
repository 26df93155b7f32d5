"""``scripts/analyze RUN_DIR...``: the micro-mechanics of every snapshot of a run (no YADE).

Writes ``RUN_DIR/analysis.csv``, one row per snapshot: loading variable (``strain``: axial strain,
or shear displacement / L), p, q and q/p of the contacts' Love-Weber stress (centroid branches;
2D: in-plane p = (s1 + s2)/2, q = (s1 - s2)/2; 3D: p = tr/3, q = sqrt(3/2 s:s)), the walls' stress
ratio from the history, the major principal stress direction, the signed anisotropies a_c, a_n, a_t, a_l (tensor estimators; ``*_fit``
from histogram fits in 2D, with R^2), the SFF predictions (first order and exact), coordination
(all, without rattlers, mechanical), the strong network's share of contacts and of the deviator,
the sliding fraction and mean mobilisation, force chains, the force-PDF exponents, the share of
particle pairs touching through several members, and the localisation since the previous
snapshot (shear-band inclination and thickness, mean particle rotation). Anisotropies, coordination
and networks use the merged contact set (one contact per particle pair), stresses the same.

And ``RUN_DIR/analysis.json``: peak and critical state from the history (:mod:`analysis.strength`)
with their sensitivity to the window, the snapshot values at the peak (the snapshot of largest
q/p) and over the critical window, and the SFF's relative error there.

Snapshot k is taken at the first step past k x (final strain / number of snapshots); that is its
``strain`` here (within one step's increment).
"""
from __future__ import annotations

import argparse
import math
import os
import sys
from pathlib import Path

import numpy as np

from shapes import records
from analysis import loading, strength

from . import contacts, fabric, forces, localisation, packing, runs, snapshot, stress


def kind(run: dict) -> str:
    return runs.kind(run)


def dimension(run: dict) -> int:
    """2 or 3 (the run's ``dim`` parameter; 3 when absent)."""
    return int(run["params"].get("dim", 3))


def snapshot_strains(run: dict, n: int) -> np.ndarray:
    """Nominal loading variable of the first ``n`` snapshots, ``(n,)``: snapshot k at k x the final
    value / ``snapshots``, the final value being the ``strain`` (biaxial) or ``displacement``
    (direct shear) parameter."""
    p = run["params"]
    final = p["strain"] if kind(run) == "biaxial" else p["displacement"]
    return np.arange(n) * final / p["snapshots"]


def _pq(sigma, dim):
    return stress.p_q(sigma, dim=dim)


def principal_direction_deg(sigma: np.ndarray, dim: int) -> float:
    """Direction of the major principal stress: 2D, degrees from x in [0, 180); 3D, degrees from
    the x axis (the shear direction of the direct shear box) in [0, 90].

    Parameters
    ----------
    sigma : (3, 3) array
        Stress tensor (Pa, compression positive).
    dim : int
        2 or 3.

    Returns
    -------
    float
        Degrees.
    """
    if dim == 2:
        w, v = np.linalg.eigh(0.5 * (sigma[:2, :2] + sigma[:2, :2].T))
        return float(np.degrees(np.arctan2(v[1, 1], v[0, 1])) % 180)
    w, v = np.linalg.eigh(0.5 * (sigma + sigma.T))
    return float(np.degrees(np.arccos(abs(v[0, 2]))))


def snapshot_row(d: dict, dim: int, mu: float, member: dict | None = None, cs: dict | None = None) -> dict:
    """The micro-mechanical state of one snapshot (see the module docstring).

    Parameters
    ----------
    d : dict
        A snapshot (:func:`analysis.snapshot.load`).
    dim : int
        2 or 3.
    mu : float
        Contact friction coefficient.
    member, cs : dict, optional
        ``contacts.per_member(d)`` and ``contacts.merged(member)`` when the caller has them already.

    Returns
    -------
    dict
        One row of ``analysis.csv`` (the module docstring's columns; stresses in Pa).
    """
    member = contacts.per_member(d) if member is None else member
    cs = contacts.merged(member) if cs is None else cs
    f = cs["fn"][:, None] * cs["normal"] + cs["ft"]
    sigma = stress.love_weber(f, cs["branch"], float(d["volume"]))
    p, q = _pq(sigma, dim)
    row = {"p": p, "q": q, "stress_ratio_contacts": q / p if p else np.nan,
           "porosity_central": 1 - packing.central_solid_fraction(d["sphere_pos"], d["sphere_radius"], dim,
                                                                  max_points=250_000),
           "n_contacts_member": len(member["fn"]), "n_contacts_merged": len(cs["fn"]),
           "multi_contact_fraction": float(np.mean(cs["multiplicity"] > 1)) if len(cs["fn"]) else 0.0}
    if dim == 2:
        a = fabric.anisotropies_2d(cs, sigma)
        fit = fabric.fourier_fits_2d(cs, sigma)
        pred = fabric.sff_2d(a)
        row.update({f"a_{k}_fit": fit[f"a_{k}_signed"] for k in "cntl"})
        row.update({f"r2_{k}": fit[f"r2_{k}"] for k in "cntl"})
    else:
        a = fabric.anisotropies_3d(cs, sigma)
        pred = fabric.sff_3d(a)
    row.update({f"a_{k}": a[f"a_{k}_signed"] for k in "cntl"})
    row["sigma_major_deg"] = principal_direction_deg(sigma, dim)
    row.update(pred)
    row.update(contacts.coordination(cs, d["particle_id"], dim, frictional=mu > 0))
    s = contacts.strong(cs)
    _, q_strong = _pq(stress.love_weber(f[s], cs["branch"][s], float(d["volume"])), dim)
    mob = contacts.mobilisation(cs, mu)
    chains = contacts.force_chains(cs)
    pdf = forces.pdf(cs["fn"])
    row.update(strong_fraction=float(s.mean()), strong_deviatoric_share=q_strong / q if q else np.nan,
               sliding_fraction=contacts.sliding_fraction(cs, mu), mean_mobilisation=float(np.nanmean(mob)),
               n_chains=chains["n_chains"], chain_particle_fraction=chains["particle_fraction"],
               chain_mean_particles=chains["mean_particles"], pdf_beta=pdf["beta"], pdf_alpha=pdf["alpha"])
    return row


def localisation_row(d0: dict, d1: dict, dim: int, d50: float) -> dict:
    """Shear band and rotations between two snapshots (same particles).

    Parameters
    ----------
    d0, d1 : dict
        Two snapshots of the same particles, in time order.
    dim : int
        2 or 3.
    d50 : float
        Median particle diameter (m): neighbourhoods of 3 d50, thickness in d50.

    Returns
    -------
    dict
        ``band_inclination_deg``, ``band_thickness_over_d50``, ``mean_abs_rotation`` (rad) and
        ``mean_incremental_strain``.
    """
    if not np.array_equal(d0["particle_id"], d1["particle_id"]):
        raise snapshot.SnapshotError("the two snapshots do not hold the same particles")
    g = localisation.displacement_gradient(d0["particle_pos"], d1["particle_pos"], 3 * d50, dim)
    e = localisation.deviatoric_strain(g)
    band = localisation.shear_band(d0["particle_pos"], e, dim)
    rot = localisation.rotation_increment(d0["particle_ori"], d1["particle_ori"], dim)
    return {"band_inclination_deg": band["inclination_deg"], "band_thickness_over_d50": band["thickness"] / d50,
            "mean_abs_rotation": float(np.mean(np.abs(rot))), "mean_incremental_strain": float(np.nanmean(e))}


def analyze_run(folder: str | Path) -> tuple[list[dict], dict]:
    """Rows of ``analysis.csv`` and the dict of ``analysis.json`` for one run folder.

    Parameters
    ----------
    folder : str or pathlib.Path
        A finished run folder with its snapshots.

    Returns
    -------
    rows : list of dict
        One per snapshot.
    summary : dict
        Peak and critical state and the snapshot values there (:func:`summary`).
    """
    folder = Path(folder)
    run = runs.load(folder)
    snaps = snapshot.files(folder)
    dim, mu, d50 = dimension(run), float(run["params"]["mu"]), float(run["params"]["d50"])
    h = run["history"]
    x_hist = h["x"]
    nominal = snapshot_strains(run, len(snaps))
    rows, prev, forces_at = [], None, []
    for k, path in enumerate(snaps):
        d = snapshot.load(path)
        # the snapshot's loading variable from its time (a run stopped at the critical state takes
        # its last snapshot off the nominal spacing); the nominal value for histories without time
        x_k = float(np.interp(float(d["time"]), h["time"], x_hist)) if "time" in h and len(x_hist) else nominal[k]
        row = {"snapshot": path.name, "strain": x_k}
        j = int(np.argmin(np.abs(x_hist - x_k)))
        row["stress_ratio_walls"] = float(h["stress_ratio"][j])
        row["porosity_walls"] = float(h["porosity"][j]) if "porosity" in h else np.nan
        member = contacts.per_member(d)
        cs = contacts.merged(member)
        row.update(snapshot_row(d, dim, mu, member, cs))
        row.update(localisation_row(prev, d, dim, d50) if prev is not None else
                   {"band_inclination_deg": np.nan, "band_thickness_over_d50": np.nan, "mean_abs_rotation": np.nan,
                    "mean_incremental_strain": np.nan})
        rows.append(row)
        forces_at.append(cs["fn"])
        prev = d
    out = summary(run, rows, x_hist)
    out["force_pdf_over_window"] = forces.pooled([f for f, r in zip(forces_at, rows) if r["strain"] >= out["window_used"][0] - 1e-12])
    out["band_since_peak"] = band_since_peak(run, snaps, rows, out, dim, d50)
    return rows, out


def band_since_peak(run: dict, snaps: list, rows: list[dict], summ: dict, dim: int, d50: float) -> dict:
    """The shear band of the strain accumulated from the peak's snapshot to the last one
    (:func:`analysis.localisation.band_between`), with the Mohr-Coulomb (45 + phi/2, peak phi)
    and Roscoe (45 + psi/2, peak dilatancy) inclinations beside it (degrees from the plane normal
    to the loading axis); ``band`` False and a reason when there is no snapshot after the peak."""
    k = int(np.argmin([abs(r["strain"] - summ["peak_at"]) for r in rows]))
    bounds = {"mohr_coulomb_deg": localisation.mohr_coulomb_deg(summ["peak_friction_deg"]),
              "roscoe_deg": localisation.roscoe_deg(summ["dilation_deg"])}
    if k >= len(snaps) - 1:
        return {"band": False, "reason": "no snapshot after the peak", **bounds}
    band, _ = localisation.band_between(snapshot.load(snaps[k]), snapshot.load(snaps[-1]), dim, d50,
                                        axial=1 if kind(run) == "biaxial" else 2)
    keep = ("band", "reason", "p_value", "contrast", "inclination_deg", "inclination_ci", "direction_deg",
            "direction_ci", "thickness", "thickness_ci", "band_fraction")
    out = {key: band[key] for key in keep if key in band}
    if "thickness" in out:
        out["thickness_over_d50"] = float(out["thickness"]) / d50
        out["thickness_ci_over_d50"] = [float(t) / d50 for t in out.get("thickness_ci", [np.nan, np.nan])]
    return {**out, "from": rows[k]["snapshot"], "to": rows[-1]["snapshot"], "strain_from": rows[k]["strain"],
            "strain_to": rows[-1]["strain"], **bounds}


def summary(run: dict, rows: list[dict], x_hist: np.ndarray) -> dict:
    """Peak and critical state, window sensitivity, and the snapshot values there.

    Parameters
    ----------
    run : dict
        A run (:func:`analysis.runs.load`).
    rows : list of dict
        Its snapshot rows (:func:`snapshot_row`).
    x_hist : (n,) array
        The loading variable of the history: ``eps1`` (biaxial) or the ``x`` column (direct shear,
    as ``yade_cases/direct_shear.py`` defines it).

    Returns
    -------
    dict
        The keys of ``analysis.json``.
    """
    h = run["history"]
    vol = strength.volume_column(h, kind(run))
    base = strength.summarise(x_hist, h["stress_ratio"], vol, kind(run), **runs.criterion(run))
    windows = {}
    for width in (0.05, 0.1, 0.2):
        for rate in (0.005, 0.01, 0.02):
            a, b, reached = strength.critical_window(x_hist, h["stress_ratio"], vol, rate=rate,
                                                     width=max(3, int(width * len(x_hist))))
            m = float(np.mean(h["stress_ratio"][a:b]))
            windows[f"width{width:g}_rate{rate:g}"] = {
                "critical_friction_deg": loading.friction_deg(m, kind(run)),
                "reached": reached}
    phis = [w["critical_friction_deg"] for w in windows.values()]
    # the peak among the snapshots (they are sparser than the history; the one nearest the
    # history's peak may still be the isotropic start)
    peak_row = max(rows[1:] or rows, key=lambda r: r["stress_ratio_contacts"])
    # the snapshots of the critical window when the criterion held, else of the end window (the
    # last snapshot at least): the values there go under "at_critical" only in the first case
    reached = bool(base["critical_reached"])
    lo, hi = base["critical_window"] if reached else base["end_window"]
    crit_rows = [r for r in rows if lo - 1e-12 <= r["strain"] <= hi + 1e-12] or [rows[-1]]
    keys = [k for k, v in rows[0].items() if isinstance(v, (int, float, np.floating, np.integer))]

    def window_mean(k):  # NaN where no snapshot of the window has the value (no warning)
        v = np.array([r[k] for r in crit_rows], dtype=float)
        return float(v[~np.isnan(v)].mean()) if (~np.isnan(v)).any() else math.nan
    crit = {k: window_mean(k) for k in keys}

    def sff_error(r):
        m = r["stress_ratio_contacts"]
        return {k: (r[k] - m) / m for k in ("sff_first_order", "sff_exact")}

    where = "critical" if reached else "end"
    return {**base, "critical_window_sensitivity": windows,
            "critical_friction_spread_deg": float(max(phis) - min(phis)),
            "at_peak": {k: float(peak_row[k]) for k in keys}, f"at_{where}": crit,
            "window_used": [float(lo), float(hi)], "window_kind": where,
            "sff_relative_error_at_peak": sff_error(peak_row), f"sff_relative_error_at_{where}": sff_error(crit),
            "n_snapshots": len(rows)}


def rejudge(folder: str | Path) -> dict:
    """Rewrite a finished run's ``summary.json`` judged again under the current critical-state
    criterion (:func:`analysis.strength.rejudged`); returns the new summary. An unfinished run
    (``interrupted``) is refused: its summary is rewritten when it ends."""
    folder = Path(folder)
    run = runs.load(folder)
    if str(run["summary"]["status"]).startswith("interrupted"):
        raise runs.RunError(f"{folder}: the run is interrupted; finish it (rerun its table line) before --rejudge")
    new = strength.rejudged(run["summary"], run["history"], kind(run))
    records.write_json(folder / "summary.json", new)
    return new


def main(argv=None) -> int:
    """Exit status: 0 when every run folder was analysed, 1 when some failed (each fails alone:
    listed on stderr and in ``failures.csv``, the others analysed)."""
    ap = argparse.ArgumentParser(prog="scripts/analyze", description=__doc__.splitlines()[0])
    ap.add_argument("run_dirs", nargs="+")
    ap.add_argument("--failures", help="the failures' list (default: failures.csv in the run folders' common parent)")
    ap.add_argument("--rejudge", action="store_true",
                    help="first judge the critical state again from the history under the current criterion "
                         "(analysis.strength's defaults) and rewrite summary.json (the loading's criterion is kept "
                         "as critical_criterion_loaded)")
    a = ap.parse_args(argv)
    folders = [Path(f) for f in a.run_dirs]
    failures = []
    for folder in folders:
        try:
            if a.rejudge:
                rejudge(folder)
            rows, summ = analyze_run(folder)
        except (runs.RunError, snapshot.SnapshotError) as err:
            failures.append({"item": str(folder), "reason": str(err)})
            continue
        except (ValueError, KeyError, IndexError) as err:  # a run folder of another shape
            failures.append({"item": str(folder), "reason": f"{type(err).__name__}: {err}"})
            continue
        records.write_csv(folder / "analysis.csv", rows)
        records.write_json(folder / "analysis.json", summ)
        print(f"[analyze] {folder}: {len(rows)} snapshots; SFF error at peak "
              f"{summ['sff_relative_error_at_peak']['sff_exact']:+.3f} (exact), at {summ['window_kind']} "
              f"{summ['sff_relative_error_at_' + summ['window_kind']]['sff_exact']:+.3f}", file=sys.stderr)
    common = Path(os.path.commonpath([f.resolve() for f in folders]))
    path = Path(a.failures) if a.failures else (common.parent if len(folders) == 1 else common) / "failures.csv"
    return 1 if records.report_failures(path, failures, "analyze") else 0


if __name__ == "__main__":
    sys.exit(main())
