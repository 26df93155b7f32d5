"""Fidelity against the number of members for a grain family, and clumps beside their grains.

``scripts/clump-curves`` writes, under ``results/clumps/``: ``fidelity_vs_n.csv`` (one row per
grain and N, the columns of :data:`fidelity.COLUMNS`), ``fig_error_vs_n.png`` (median and range
over the family of volume error, inertia error, 1 - IoU, max surface distance, and the cost side:
r_min / r_eq, which sets the stable time step dt ~ r_min sqrt(rho / E), and N, which sets the
contact count) and ``fig_clumps.png`` (silhouettes of grains with their clumps in three views).
Family (default): seeded angular synthetic grains, until the 3D synthesis stage supplies sand grains.

``scripts/clump-curves --flat-faces`` instead measures flat faces: the cube and a 2:1:1 box at
N = 10, 20, 50, 100, 150 and 200 members, with and without the refinement stage, beside the best
published figure (IoU about 0.92 on a cube, reached only with 187 spheres, as cited in the
project's issue on clump fidelity) -> ``flat_faces.csv``, ``fig_flat_faces.png`` and the measured
clumps, ``flat_faces_clumps.npz``. Each row: volume error, principal-inertia error, IoU (and the
rest of :data:`fidelity.COLUMNS`) and the seconds to make the clump. ``--flat-grains`` measures one
of the two and ``--ns`` some N (parts run side by side, ``results/clumps/flat_faces_parts/``);
``--from-csv`` merges such parts, or redraws the figure from the committed table, without
measuring. ``--flat-share S`` measures the flat-face placement rule instead
(:attr:`ClumpSettings.flat_share`, ``results/clumps/flat_face_rules/``), ``--no-refine`` placement
alone; ``--regions NPZ...`` splits the error of saved clumps into interior, face, edge and corner
regions (:func:`region_rows`) -> ``flat_regions.csv``.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from .. import records
from ..geometry3d import solids
from . import fidelity, skeleton
from .skeleton import ClumpSettings

REPO = records.REPO
NS = (1, 2, 5, 10, 20, 50)


def family(n_grains: int = 6) -> list[solids.Solid]:
    return [solids.angular_grain(seed) for seed in range(n_grains)]


def curves(grains, ns=NS, seed: int = 0):
    rows, kept = [], {}
    for g in grains:
        mask, h, origin = g.grid(64)
        for n in ns:
            t0 = time.perf_counter()
            res = skeleton.skeleton_clump(mask, h, origin, g.volume, g.inertia, ClumpSettings(n_spheres=n), g.name)
            row = fidelity.report(g, res["centres"], res["radii"], "skeleton", time.perf_counter() - t0, seed=seed)
            rows.append(row)
            kept[(g.name, n)] = (res["centres"], res["radii"])
            print(f"[clump-curves] {g.name} N={n}: volume error {row['volume_error']:.4f}, IoU {row['iou']:.4f}",
                  file=sys.stderr, flush=True)
    return rows, kept


FLAT_NS = (10, 20, 50, 100, 150, 200)
#: Best published IoU on a cube and the members it took (cited in the project's issue on clump fidelity).
CUBE_PUBLISHED = (187, 0.92)


def flat_grains() -> list[solids.Solid]:
    """The cube (side 1) and the 2:1:1 box (sides 2, 1, 1) of the flat-face measurement."""
    return [solids.box(0.5, 0.5, 0.5, "cube"), solids.box(1.0, 0.5, 0.5, "box_2_1_1")]


def clump_key(grain: str, method: str, n: int) -> str:
    """Name of one clump in ``flat_faces_clumps.npz`` (arrays ``<key>/centres`` and ``<key>/radii``)."""
    return f"{grain}/{method}/{n}"


def method_name(refine: bool, flat_share: float = 0.0) -> str:
    """``skeleton``, with ``+flat<share>`` under the flat-face rule and ``+refine`` when refined."""
    return "skeleton" + (f"+flat{flat_share:g}" if flat_share else "") + ("+refine" if refine else "")


def flat_faces(ns=FLAT_NS, seed: int = 0, only=None, flat_share: float = 0.0, refines=(False, True)):
    """Fidelity rows of the cube and the 2:1:1 box (those named in ``only``, or both), skeleton
    placement (under the flat-face rule when ``flat_share`` > 0, :class:`ClumpSettings`) without and
    with refinement (``refines``), at each N of ``ns``, and the clumps measured
    (``{clump_key: (centres (n, 3), radii (n,))}``, lengths in the grain's units)."""
    rows, clumps = [], {}
    for g in [g for g in flat_grains() if not only or g.name in only]:
        mask, h, origin = g.grid(64)
        for n in ns:
            for refine in refines:
                t0 = time.perf_counter()
                res = skeleton.skeleton_clump(mask, h, origin, g.volume, g.inertia,
                                              ClumpSettings(n_spheres=n, refine=refine, seed=seed,
                                                            flat_share=flat_share), g.name)
                row = fidelity.report(g, res["centres"], res["radii"], method_name(refine, flat_share),
                                      time.perf_counter() - t0, seed=seed)
                row.update(n_requested=n, refined=bool(res["refined"]))
                rows.append(row)
                clumps[clump_key(g.name, row["method"], n)] = (res["centres"], res["radii"])
                print(f"[clump-curves] {g.name} N={n} {row['method']}: volume error {row['volume_error']:.4f}, "
                      f"inertia error {row['inertia_error']:.4f}, IoU {row['iou']:.4f}, {row['seconds']:.1f} s",
                      file=sys.stderr, flush=True)
    return rows, clumps


def write_clumps(path, clumps) -> Path:
    """Write ``{key: (centres, radii)}`` as one ``.npz`` (``<key>/centres``, ``<key>/radii``), atomically."""
    import io
    buf = io.BytesIO()
    np.savez(buf, **{f"{k}/{part}": a for k, (c, r) in clumps.items() for part, a in (("centres", c), ("radii", r))})
    return records.write_bytes(path, buf.getvalue())


def read_clumps(path) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """The clumps of a ``flat_faces_clumps.npz`` (:func:`write_clumps`)."""
    with np.load(path) as z:
        keys = sorted({k.rsplit("/", 1)[0] for k in z.files})
        return {k: (z[f"{k}/centres"], z[f"{k}/radii"]) for k in keys}


def region_rows(clumps, width: float = 0.1) -> list[dict]:
    """Where each clump's error sits: per region of :func:`flat.error_by_region` (band ``width``
    times the equivalent radius, on the grid of :func:`fidelity.iou`), the grain volume, missing and
    extra volume and share of the symmetric difference, and the members whose sphere reaches the
    region's planes (:func:`flat.members_by_region` within one generation voxel): count and median
    radius over r_eq. ``clumps``: ``{clump_key: (centres, radii)}`` of the flat grains."""
    from . import flat
    grains = {g.name: g for g in flat_grains()}
    rows = []
    for key, (c, r) in clumps.items():
        grain, method, n = key.split("/")
        g = grains[grain]
        mask, h, origin = g.grid(64)
        planes = flat.detect_planes(mask, h, origin)
        pts, inside, union, cell = fidelity.iou_grid(g, c, r)
        members = flat.members_by_region(c, r, planes, h)
        for k, row in enumerate(flat.error_by_region(pts, inside, union, planes, width * g.equivalent_radius,
                                                     cell ** 3)):
            rk = r[members == k] / g.equivalent_radius
            rows.append({"grain": grain, "method": method, "n_spheres": int(n), "planes": len(planes), **row,
                         "members": len(rk), "member_radius_median": float(np.median(rk)) if len(rk) else float("nan")})
    return rows


def read_flat_rows(paths) -> list[dict]:
    """Rows of flat_faces.csv files, numbers as numbers, in the measurement's order (grain as in
    :func:`flat_grains`, then N, unrefined before refined); a later file's row replaces an earlier
    one of the same grain, method and N."""
    import csv

    from .comparison import typed_row
    merged = {}
    for path in paths:
        with open(path, newline="") as f:
            for r in map(typed_row, csv.DictReader(f)):
                merged[(r["grain"], r["method"], r["n_requested"])] = r
    order = {g.name: i for i, g in enumerate(flat_grains())}
    return sorted(merged.values(), key=lambda r: (order.get(r["grain"], len(order)), r["grain"], r["n_requested"],
                                                  r["method"].endswith("+refine"), r["method"]))


def figure_flat_faces(rows):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    keys = [("volume_error", "volume error"), ("inertia_error", "principal-inertia error (max)"),
            ("one_minus_iou", "1 - IoU")]
    grains = list(dict.fromkeys(r["grain"] for r in rows))
    fig, axes = plt.subplots(len(grains), 3, figsize=(12, 3.3 * len(grains)), squeeze=False)
    for i, g in enumerate(grains):
        for ax, (k, label) in zip(axes[i], keys):
            for meth in dict.fromkeys(r["method"] for r in rows if r["grain"] == g):
                sel = [r for r in rows if r["grain"] == g and r["method"] == meth]
                mk = ("s" if "+flat" in meth else "o") + ("-" if meth.endswith("+refine") else "--")
                ax.plot([r["n_spheres"] for r in sel],
                        [max(r[k] if k != "one_minus_iou" else 1 - r["iou"], 1e-7) for r in sel], mk, label=meth)
            if g == "cube" and k == "one_minus_iou":
                ax.plot([CUBE_PUBLISHED[0]], [1 - CUBE_PUBLISHED[1]], "k*", ms=10, label="best published (N = 187)")
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.set_xlabel("members N")
            ax.set_title(f"{g}: {label}", fontsize=9)
            ax.grid(True, which="both", lw=0.3)
            ax.legend(fontsize=7)
    fig.tight_layout()
    return fig


def figure_curves(rows):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    keys = [("volume_error", "volume error"), ("inertia_error", "principal-inertia error (max)"),
            ("one_minus_iou", "1 - IoU"), ("surface_distance_max", "max surface distance / d_eq"),
            ("rmin_over_req", "r_min / r_eq (time step ~ r_min)"), ("seconds", "generation time (s)")]
    for r in rows:
        r["one_minus_iou"] = 1 - r["iou"]
    ns = sorted({r["n_spheres"] for r in rows})
    fig, axes = plt.subplots(2, 3, figsize=(12, 6.5))
    for ax, (k, label) in zip(axes.flat, keys):
        v = [np.array([r[k] for r in rows if r["n_spheres"] == n]) for n in ns]
        ax.fill_between(ns, [x.min() for x in v], [x.max() for x in v], alpha=0.25, lw=0)
        ax.plot(ns, [np.median(x) for x in v], "o-")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("members N")
        ax.set_title(label, fontsize=9)
        ax.grid(True, which="both", lw=0.3)
    fig.suptitle(f"Skeleton clumps of {len({r['grain'] for r in rows})} angular grains: median (line) and range (band)",
                 fontsize=10)
    fig.tight_layout()
    return fig


def figure_clumps(grains, kept, ns=(5, 20, 50)):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import PolyCollection
    fig, axes = plt.subplots(len(grains[:3]), len(ns) * 2, figsize=(2.2 * len(ns) * 2, 2.3 * len(grains[:3])),
                             squeeze=False)
    for row, g in zip(axes, grains[:3]):
        for j, n in enumerate(ns):
            c, r = kept[(g.name, n)]
            for view, ax in enumerate(row[2 * j:2 * j + 2]):
                axis = (0, 1) if view == 0 else (0, 2)
                tri = g.vertices[g.faces][:, :, axis]
                ax.add_collection(PolyCollection(tri, facecolor="0.8", edgecolor="none"))
                for cc, rr in zip(c, r):
                    ax.add_patch(plt.Circle(cc[list(axis)], rr, fill=False, lw=0.5, color="tab:red"))
                ax.set_aspect("equal")
                ax.autoscale_view()
                ax.axis("off")
                ax.set_title(f"{g.name}, N = {n}, {'xy' if view == 0 else 'xz'}", fontsize=7)
    fig.suptitle("Grain silhouettes (grey) and their clump members (red), two views", fontsize=10)
    fig.tight_layout()
    return fig


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="scripts/clump-curves", description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(REPO / "results" / "clumps"))
    ap.add_argument("--grains", type=int, default=6)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--flat-faces", action="store_true", help="the cube and the 2:1:1 box at 10-200 members instead")
    ap.add_argument("--ns", type=int, nargs="+", default=list(FLAT_NS), help="members, with --flat-faces")
    ap.add_argument("--flat-grains", nargs="+", choices=[g.name for g in flat_grains()],
                    help="with --flat-faces: measure only these grains (default: both)")
    ap.add_argument("--from-csv", nargs="+", help="with --flat-faces: merge these flat_faces.csv files (parts run "
                                                  "side by side, or the committed table) instead of measuring")
    ap.add_argument("--flat-share", type=float, default=0.0,
                    help="with --flat-faces: the flat-face rule's share of members (ClumpSettings.flat_share)")
    ap.add_argument("--no-refine", action="store_true", help="with --flat-faces: placement only")
    ap.add_argument("--regions", nargs="+", metavar="NPZ",
                    help="with --flat-faces: where the error of these flat_faces_clumps.npz sits -> flat_regions.csv")
    a = ap.parse_args(argv)
    out = Path(a.out)
    if a.flat_faces and a.regions:
        rows = [row for path in a.regions for row in region_rows(read_clumps(path))]
        records.write_csv(out / "flat_regions.csv", rows, list(rows[0]))
        records.write_json(out / "flat_regions_provenance.json", records.provenance(a.regions, vars(a)))
        return 0
    if a.flat_faces:
        if a.from_csv:
            rows = read_flat_rows(a.from_csv)
        else:
            rows, clumps = flat_faces(tuple(a.ns), seed=a.seed, only=a.flat_grains, flat_share=a.flat_share,
                                      refines=(False,) if a.no_refine else (False, True))
            write_clumps(out / "flat_faces_clumps.npz", clumps)
        records.write_csv(out / "flat_faces.csv", rows, ["grain", "method", "n_requested", *fidelity.COLUMNS[2:],
                                                         "refined"])
        records.write_figure(out / "fig_flat_faces.png", figure_flat_faces(rows), "scripts/clump-curves --flat-faces")
        records.write_json(out / "flat_faces_provenance.json", records.provenance(a.from_csv or [], vars(a)))
        return 0
    grains = family(a.grains)
    rows, kept = curves(grains, seed=a.seed)
    records.write_csv(out / "fidelity_vs_n.csv", rows, fidelity.COLUMNS)
    records.write_figure(out / "fig_error_vs_n.png", figure_curves(rows), "scripts/clump-curves")
    records.write_figure(out / "fig_clumps.png", figure_clumps(grains, kept), "scripts/clump-curves")
    records.write_json(out / "curves_provenance.json", records.provenance([], vars(a) | {"ns": list(NS)}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
