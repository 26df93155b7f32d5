"""How well a clump of spheres reproduces its grain: the fidelity report (docs/methods.md#84-fidelity-report).

Every method's clump is measured the same way, against the grain's reference properties:
volume error, principal-inertia error (max over the three), principal-axis misalignment, IoU on
a fine grid, mean and max surface distance, 2D descriptors of silhouettes in random orientations,
N, r_min / r_eq. Lengths in the report are relative to the grain's equivalent diameter.
"""
from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from ..characterize2d import indexes
from ..characterize2d import outline as ol
from ..characterize2d.imaging import mask_outline
from ..geometry3d import projection
from . import sphere_union
from .skeleton import union_depth
from .solids import Solid

#: Columns of fidelity.csv, in order.
COLUMNS = ["grain", "method", "n_spheres", "volume_error", "inertia_error", "axis_misalignment_deg", "iou",
           "surface_distance_mean", "surface_distance_max", "projection_aspect_ratio_error",
           "projection_circularity_error", "projection_convexity_error", "rmin_over_req", "rmax_over_req",
           "mass_method", "seconds"]


def principal(inertia: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Principal moments (ascending) and axes (columns, right-handed)."""
    w, v = np.linalg.eigh(inertia)
    if np.linalg.det(v) < 0:
        v[:, 2] = -v[:, 2]
    return w, v


def axis_misalignment(ref_inertia: np.ndarray, inertia: np.ndarray, gap: float = 0.02) -> float:
    """Largest angle (degrees) between corresponding principal axes, over the axes the grain
    defines (a moment separated from the other two by more than ``gap``, relative); NaN when none
    is (sphere, cube)."""
    w0, v0 = principal(ref_inertia)
    _, v1 = principal(inertia)
    angles = []
    for k in range(3):
        others = np.delete(w0, k)
        if np.all(np.abs(others - w0[k]) > gap * w0[k]):
            angles.append(np.degrees(np.arccos(min(1.0, abs(float(v0[:, k] @ v1[:, k]))))))
    return float(max(angles)) if angles else float("nan")


def _grid_points(lo, hi, n_long):
    h = float(np.max(hi - lo)) / n_long
    shape = np.ceil((hi - lo) / h).astype(int) + 2
    origin = lo - h
    axes = [origin[k] + (np.arange(shape[k]) + 0.5) * h for k in range(3)]
    return np.stack(np.meshgrid(*axes, indexing="ij"), -1), h, origin, tuple(shape)


def iou_grid(solid: Solid, centres: np.ndarray, radii: np.ndarray, n_long: int = 96):
    """The grid on which :func:`iou` compares grain and clump: cell centres ``(P, 3)``, inside the
    grain ``(P,)`` bool, inside the union ``(P,)`` bool, and the cell size h (grain units)."""
    lo = np.minimum(solid.vertices.min(0), (centres - radii[:, None]).min(0))
    hi = np.maximum(solid.vertices.max(0), (centres + radii[:, None]).max(0))
    pts, h, origin, shape = _grid_points(lo, hi, n_long)
    pts = pts.reshape(-1, 3)
    return pts, solid.sample(h, origin, shape).ravel(), union_depth(pts, centres, radii) >= 0, h


def iou(solid: Solid, centres: np.ndarray, radii: np.ndarray, n_long: int = 96) -> float:
    """Intersection over union of grain and clump on a grid of ``n_long`` cells along the longer
    side of their common bounding box (independent of the generation grid)."""
    _, a, b, _ = iou_grid(solid, centres, radii, n_long)
    return float(np.count_nonzero(a & b) / np.count_nonzero(a | b))


def surface_samples(solid: Solid, n: int, seed: int = 0) -> np.ndarray:
    """``n`` points uniform on the grain's mesh surface (seeded)."""
    rng = np.random.default_rng(seed)
    tri = solid.vertices[solid.faces]
    area = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    k = rng.choice(len(tri), n, p=area / area.sum())
    u, v = rng.random(n), rng.random(n)
    flip = u + v > 1
    u[flip], v[flip] = 1 - u[flip], 1 - v[flip]
    t = tri[k]
    return t[:, 0] + u[:, None] * (t[:, 1] - t[:, 0]) + v[:, None] * (t[:, 2] - t[:, 0])


def clump_surface_samples(centres: np.ndarray, radii: np.ndarray, n: int) -> np.ndarray:
    """About ``n`` points on the surface of the union (Fibonacci points on each sphere, in
    proportion to its area, kept where no other member covers them)."""
    share = radii ** 2 / np.sum(radii ** 2)
    out = []
    for i, (c, r) in enumerate(zip(centres, radii)):
        m = max(16, int(n * share[i]))
        k = np.arange(m) + 0.5
        z = 1 - 2 * k / m
        phi = np.pi * (1 + 5 ** 0.5) * k
        p = c + r * np.column_stack([np.sqrt(1 - z * z) * np.cos(phi), np.sqrt(1 - z * z) * np.sin(phi), z])
        others = np.delete(np.arange(len(radii)), i)
        if len(others):
            d = np.linalg.norm(p[:, None] - centres[others][None], axis=-1) < radii[others][None] * (1 - 1e-9)
            p = p[~d.any(axis=1)]
        out.append(p)
    return np.vstack(out)


def surface_distance(solid: Solid, centres, radii, n: int = 20000, seed: int = 0) -> tuple[float, float]:
    """Mean (symmetric) and max (Hausdorff) distance between the two surfaces, point-sampled."""
    a = surface_samples(solid, n, seed)
    b = clump_surface_samples(centres, radii, n)
    da, db = cKDTree(b).query(a)[0], cKDTree(a).query(b)[0]
    return float(0.5 * (da.mean() + db.mean())), float(max(da.max(), db.max()))


def _indexes(mask: np.ndarray):
    p = ol.clean_outline(mask_outline(mask, 1.0))
    return indexes.aspect_ratio(p), indexes.circularity(p), indexes.convexity(p)


def projection_errors(solid: Solid, centres, radii, n_views: int = 12, seed: int = 0, pixels: int = 96):
    """Mean absolute difference of aspect ratio, circularity and convexity between the
    silhouettes of grain and clump in ``n_views`` random orientations (uniform on SO(3), seeded),
    both rasterised in the same frame and traced by the 2D pipeline."""
    errs = []
    for rot in projection.random_rotations(n_views, seed):
        v = rot.apply(solid.vertices - solid.centroid)
        c = rot.apply(centres - solid.centroid)
        pixel, lo, shape = projection.frame(np.minimum(v.min(0), (c - radii[:, None]).min(0))[:2],
                                            np.maximum(v.max(0), (c + radii[:, None]).max(0))[:2], pixels)
        tri = v[solid.faces]
        front = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])[:, 2] > 0
        g = _indexes(projection.raster(shape, lo, pixel, triangles=tri[front][:, :, :2]))
        k = _indexes(projection.raster(shape, lo, pixel, discs=(c[:, :2], radii)))
        errs.append(np.abs(np.subtract(k, g)))
    return np.mean(errs, axis=0)


def report(solid: Solid, centres, radii, method: str, seconds: float, mass=None, seed: int = 0) -> dict:
    """The fidelity row of one clump (see :data:`COLUMNS`). ``mass``: the union's properties if
    already computed; otherwise they are computed to a relative standard error of 1e-3, ten times
    below the smallest error reported here."""
    centres, radii = np.asarray(centres, float), np.asarray(radii, float)
    mass = mass or sphere_union.mass_properties(centres, radii, rel_tol=1e-3, seed=seed)
    w0 = np.sort(np.linalg.eigvalsh(solid.inertia))
    w1 = np.sort(np.linalg.eigvalsh(mass["inertia"]))
    d_eq = 2 * solid.equivalent_radius
    smean, smax = surface_distance(solid, centres, radii, seed=seed)
    pe = projection_errors(solid, centres, radii, seed=seed)
    return {
        "grain": solid.name, "method": method, "n_spheres": len(radii),
        "volume_error": abs(mass["volume"] - solid.volume) / solid.volume,
        "inertia_error": float(np.max(np.abs(w1 - w0) / w0)),
        "axis_misalignment_deg": axis_misalignment(solid.inertia, mass["inertia"]),
        "iou": iou(solid, centres, radii),
        "surface_distance_mean": smean / d_eq, "surface_distance_max": smax / d_eq,
        "projection_aspect_ratio_error": float(pe[0]), "projection_circularity_error": float(pe[1]),
        "projection_convexity_error": float(pe[2]),
        "rmin_over_req": float(radii.min() / solid.equivalent_radius),
        "rmax_over_req": float(radii.max() / solid.equivalent_radius),
        "mass_method": mass["method"], "seconds": seconds,
    }
