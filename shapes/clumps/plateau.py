"""What limits the refined clump's IoU on the 2:1:1 ellipsoid (``scripts/ellipsoid-plateau``).

On the comparison's ellipsoid (results/clumps/comparison.md) the refined clump's IoU stayed at
0.980-0.982 from N = 10 to 50 while its volume error was 0 and its inertia error 0.2 %. This
measures, at N = 20 and 50, one change at a time against the default: the placement alone; the
generation grid (voxels along the longest side); the protrusion cap; the sample budget; the weight
of the volume and moment terms; the L-BFGS-B iterations per stage; r_min. Each row: the exact
union's volume and principal-inertia errors, the IoU with the grain (:func:`fidelity.iou`, 96 cells,
as the comparison measures it), the IoU with the generation grid's mask, how many members sit at
r_min or at the protrusion cap, and the seconds. Writes ``ellipsoid_plateau.csv`` and ``.md``.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from .. import records
from . import fidelity, refine, skeleton, solids, sphere_union
from .skeleton import ClumpSettings

#: The defaults of :func:`refine.refine`. budget: a factor of :func:`refine.default_budget` (30 000 points up to N = 50), or 0 for
#: :func:`refine.whole_band_budget`; blur: voxels (0: the voxels themselves are fitted, see :func:`refine.refine`).
DEFAULT = dict(resolution=64, protrusion=0.05, budget=1.0, moments=50.0, max_iter=40, r_min=0.1, refine=True, blur=0.0)
VARIANTS = {
    "placement only": dict(refine=False),
    "default": {},
    "grid 96": dict(resolution=96),
    "grid 128": dict(resolution=128),
    "protrusion 0.025": dict(protrusion=0.025),
    "protrusion 0.10": dict(protrusion=0.10),
    "budget x4": dict(budget=4.0),
    "moments 5": dict(moments=5.0),
    "moments 0": dict(moments=0.0),
    "max_iter 160": dict(max_iter=160),
    "r_min 0.402": dict(r_min=0.402),
    "sub-voxel surface": dict(blur=1.0),
    "sub-voxel surface, grid 96": dict(blur=1.0, resolution=96),
    "sub-voxel surface, moments 5": dict(blur=1.0, moments=5.0),
    "budget x16": dict(budget=16.0),
    "budget x4, sub-voxel surface": dict(budget=4.0, blur=1.0),
    "budget x4, sub-voxel surface, moments 5": dict(budget=4.0, blur=1.0, moments=5.0),
    "budget x16, sub-voxel surface": dict(budget=16.0, blur=1.0),
    "budget x8, sub-voxel surface, grid 96": dict(budget=8.0, blur=1.0, resolution=96),
    "band sampled whole, sub-voxel surface": dict(budget=0.0, blur=1.0),
    "band sampled whole, sub-voxel surface, grid 96": dict(budget=0.0, blur=1.0, resolution=96),
    "band sampled whole, sub-voxel surface, r_min 0.402": dict(budget=0.0, blur=1.0, r_min=0.402),
}
COLUMNS = ["grain", "variant", "n", "volume_error", "inertia_error", "iou", "grid_iou", "refined", "at_r_min", "at_cap",
           "rmin_over_req", "seconds", *DEFAULT]


def measure(name: str, n: int, seed: int = 0, grain: str = "ellipsoid_2_1_1") -> dict:
    """One row: the clump of ``n`` members of one of the comparison's grains under variant ``name``."""
    from .comparison import grains
    p = {**DEFAULT, **VARIANTS[name]}
    s = next(g for g in grains() if g.name == grain)
    req = s.equivalent_radius
    mask, h, o = s.grid(p["resolution"])
    t0 = time.perf_counter()
    k = skeleton.skeleton_clump(mask, h, o, s.volume, s.inertia,
                                ClumpSettings(n_spheres=n, r_min=p["r_min"], protrusion=p["protrusion"],
                                              resolution=p["resolution"], refine=False, seed=seed))
    c, r, kept, grid_iou = k["centres"], k["radii"], False, k["grid_iou"]
    cap_len = p["protrusion"] * 2 * req
    if p["refine"]:
        res = refine.refine(c, r, mask, h, o, s.volume, s.inertia, p["r_min"] * req, cap_len, seed,
                            budget=int(p["budget"] * refine.default_budget(n)) if p["budget"] else "band", max_iter=p["max_iter"],
                            moments=p["moments"], blur=p["blur"])
        c, r, kept = res["centres"], res["radii"], res["refined"]
        grid_iou = 1 - (res["scores_refined"] if kept else res["scores_start"])[2]
    sec = time.perf_counter() - t0
    pad = int(np.ceil(cap_len / h)) + 4
    sd = refine._Field(refine.signed_distance(np.pad(mask, pad), h), h, o - pad * h)(c)[0]
    m = sphere_union.mass_properties(c, r, rel_tol=1e-3, seed=seed)
    w0, w = np.sort(np.linalg.eigvalsh(s.inertia)), np.sort(np.linalg.eigvalsh(m["inertia"]))
    return {"grain": grain, "variant": name, "n": n, "volume_error": abs(m["volume"] - s.volume) / s.volume,
            "inertia_error": float(np.max(np.abs(w - w0) / w0)), "iou": fidelity.iou(s, c, r),
            "grid_iou": float(grid_iou), "refined": kept,
            "at_r_min": int(np.sum(r <= p["r_min"] * req * (1 + 1e-6))),
            "at_cap": int(np.sum(r >= sd + cap_len - 1e-3 * h)), "rmin_over_req": float(r.min() / req),
            "seconds": sec, **p}


def table(rows: list[dict]) -> list[str]:
    base = {(r["grain"], r["n"]): r["iou"] for r in rows if r["variant"] == "default"}
    lines = ["| grain | variant | N | volume error | inertia error | IoU (96 cells, true shape) | change vs default | "
             "IoU with the generation mask | refined kept | members at r_min / at the cap | r_min / r_eq | seconds |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        d = r["iou"] - base.get((r["grain"], r["n"]), float("nan"))
        lines.append(f"| {r['grain']} | {r['variant']} | {r['n']} | {r['volume_error']:.4f} | {r['inertia_error']:.4f} | "
                     f"{r['iou']:.4f} | {d:+.4f} | {r['grid_iou']:.4f} | {r['refined']} | {r['at_r_min']} / "
                     f"{r['at_cap']} | {r['rmin_over_req']:.3f} | {r['seconds']:.0f} |")
    return lines


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="scripts/ellipsoid-plateau", description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(records.REPO / "results" / "clumps"))
    ap.add_argument("--ns", type=int, nargs="+", default=[20, 50])
    ap.add_argument("--variants", nargs="+", default=list(VARIANTS), choices=list(VARIANTS))
    ap.add_argument("--append", action="store_true", help="add to (replace the same rows of) the existing CSV")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--grains", nargs="+", default=["ellipsoid_2_1_1"], help="of the comparison's grains")
    a = ap.parse_args(argv)
    out = Path(a.out)
    rows = []
    if a.append and (out / "ellipsoid_plateau.csv").exists():
        import csv
        with open(out / "ellipsoid_plateau.csv", newline="") as f:
            for r in csv.DictReader(f):
                rows.append({k: (v if k in ("variant", "grain") else v == "True" if k in ("refined", "refine") else float(v))
                             for k, v in r.items() if v != ""})
                rows[-1]["n"] = int(rows[-1]["n"])
                rows[-1] = {**DEFAULT, "grain": "ellipsoid_2_1_1", **rows[-1]}
    for grain, name, n in [(g, v, n) for g in a.grains for v in a.variants for n in a.ns]:
        row = measure(name, n, a.seed, grain)
        rows = [r for r in rows if (r["grain"], r["variant"], r["n"]) != (grain, name, n)] + [row]
        print(f"[plateau] {grain} {name} N={n}: IoU {row['iou']:.4f}, volume {row['volume_error']:.4f}, inertia "
              f"{row['inertia_error']:.4f}, {row['seconds']:.0f} s", file=sys.stderr, flush=True)
        order = {v: i for i, v in enumerate(VARIANTS)}
        rows.sort(key=lambda r: (r["grain"] != "ellipsoid_2_1_1", r["grain"], order.get(r["variant"], 99), r["n"]))
        records.write_csv(out / "ellipsoid_plateau.csv", rows, COLUMNS)
        records.write_text(out / "ellipsoid_plateau.md", "\n".join(
            ["# What limits the refined clump's IoU on the 2:1:1 ellipsoid", "",
             "Made by `scripts/ellipsoid-plateau` (`shapes/clumps/plateau.py`): one change at a time against the "
             "comparison's settings (64 voxels along the longest side, protrusion 0.05 d_eq, r_min 0.1 r_eq, "
             "default sample budget, moment weight 50, 40 L-BFGS-B iterations per smoothing stage), seed "
             f"{a.seed}. IoU as `shapes/clumps/fidelity.py` measures it (96 cells, against the true ellipsoid); "
             "volume and inertia errors of the exact union. The surface estimates' own ceiling (IoU with the true "
             "ellipsoid on an independent 157-cell grid, one-off check): the 64-voxel mask 0.964, its blurred "
             "(1 voxel) 0.5 level set 0.988; at 96 voxels 0.974 and 0.993.", "", *table(rows), ""]) + "\n")
        records.write_json(out / "ellipsoid_plateau_provenance.json",
                           records.provenance([], {"ns": a.ns, "variants": a.variants, "seed": a.seed,
                                                   "grains": a.grains, "default": DEFAULT,
                                                   "variants_defined": VARIANTS}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
