"""Refinement of a clump: centres and radii moved to minimise the volume between union and grain.

The skeleton placement (:mod:`skeleton`) puts inscribed balls on the medial axis and inflates them
all by one amount; it leaves gaps between members on smooth surfaces and cannot trade one member's
size against another's. This stage adjusts every centre and radius of a clump of fixed N to
minimise the volume of the symmetric difference between the union and the grain, subject to

- ``r_i >= r_min`` (bounds of the optimiser);
- containment: no member reaches further than ``max_protrusion`` beyond the grain,
  ``r_i <= s(c_i) + max_protrusion`` with ``s`` the signed distance to the grain's surface
  (quadratic penalty during the search, then each radius clipped to it exactly);
- the given N.

Grain. By default the generation grid's voxels. Optionally (``blur`` > 0) the indicator blurred by
a Gaussian of ``blur`` voxels, its 0.5 level set interpolated trilinearly (:func:`smooth_indicator`):
a sub-voxel surface, which the sample points' labels and the IoU of :func:`scores` then both use.
On the 2:1:1 ellipsoid this (``blur=1``) and the whole surface band in the sample
(``budget="band"``, :func:`whole_band_budget`) raised the IoU from 0.982 / 0.981 to 0.989 / 0.988
at N = 20 / 50 (results/clumps/ellipsoid_plateau.md); not yet the default (see :func:`refine`).

Objective. The union is the set where the union depth ``phi(x) = max_i (r_i - |x - c_i|)`` is
positive; its indicator is smoothed to ``U = sigmoid(phi / eps)``, and the symmetric difference is
``int G (1 - U) + (1 - G) U`` over sample points (``G``: the grain's voxel indicator). The points
are jittered inside the grid's voxels (seeded), all of them within a band around the surface and a
random share of the deep interior, weighted by the inverse of their sampling rate. The gradient is
analytic: each point pulls on its deepest member only (the subgradient of the max), with
``d phi / d r_i = 1`` and ``d phi / d c_i = (x - c_i) / |x - c_i|``. Added to it: the squared
relative errors of the smoothed union's volume, first and second moments against the grain's
(:func:`objective`). Minimised by ``scipy.optimize`` L-BFGS-B with ``eps`` shrunk from one voxel to
an eighth of one (:data:`EPS_STAGES`, continuation).

Never worse than the start: both clumps are scored by the exact union mass properties
(:func:`sphere_union.mass_properties`, as :func:`fidelity.report` does) against the grain's
reference volume and principal moments, and by the IoU with the grain's grid; the refined clump is
kept only when it is no worse on any of the three (see :func:`accept` for the noise floor).
Before that, one common change of all radii matches the union's exact volume to the grain's
(:func:`trim_volume`).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage, optimize

from . import sphere_union

#: Smoothing widths of the continuation, in voxels.
EPS_STAGES = (1.0, 0.5, 0.25, 0.12)
#: Sample points: at least BUDGET_MIN, and BUDGET_PER_MEMBER per member beyond that (N > 50). With a
#: fixed 30 000, the refined cube and 2:1:1 box were refused (worse than their start) at N = 100-200;
#: with 600 per member both are kept at N = 100 and the box at 150, and better (results/clumps/flat_faces.csv,
#: docs/methods.md#85-refinement-flat-faces-and-the-library).
BUDGET_MIN, BUDGET_PER_MEMBER = 30_000, 600


def default_budget(n: int) -> int:
    """Sample points for a clump of ``n`` members: ``max(BUDGET_MIN, BUDGET_PER_MEMBER * n)``."""
    return max(BUDGET_MIN, BUDGET_PER_MEMBER * n)


def whole_band_budget(mask: np.ndarray, h: float, band: float, n: int) -> int:
    """The budget at which :func:`sample_points` takes every voxel of the band around the surface
    (three quarters of it), and at least :func:`default_budget`. On the 2:1:1 ellipsoid at 64
    voxels, the 30 000 points of the fixed budget sampled half the band, and that sampling noise cost
    0.005 of IoU at N = 20 and 50 (results/clumps/ellipsoid_plateau.md)."""
    near = int(np.count_nonzero(np.abs(signed_distance(mask, h)) <= band))
    return max(default_budget(n), int(np.ceil(near / 0.75)))


def signed_distance(mask: np.ndarray, h: float) -> np.ndarray:
    """Signed distance of voxel centres to the grain's surface, ``> 0`` inside (physical units;
    the boundary taken half a voxel beyond the last inside centre, as in :mod:`skeleton`)."""
    inside = ndimage.distance_transform_edt(mask) * h - h / 2
    outside = ndimage.distance_transform_edt(~mask) * h - h / 2
    return np.where(mask, inside, -outside)


def smooth_indicator(mask: np.ndarray, h: float, origin: np.ndarray, blur: float) -> "_Field":
    """The grain's indicator blurred by a Gaussian of ``blur`` voxels and interpolated trilinearly:
    its 0.5 level set is a sub-voxel estimate of the surface, smoother than the voxels' staircase
    (on the 2:1:1 ellipsoid at 64 voxels: IoU 0.988 with the true shape at ``blur`` = 1, against
    0.964 for the voxels themselves; results/clumps/ellipsoid_plateau.md)."""
    return _Field(ndimage.gaussian_filter(mask.astype(float), blur), h, origin)


def sample_points(mask: np.ndarray, h: float, origin: np.ndarray, band: float, budget: int, seed: int,
                  blur: float = 0.0):
    """Jittered sample points, their grain indicator and weights (volume each point stands for).

    Voxels within ``band`` of the surface (signed distance in ``[-band, band]``) get three
    quarters of ``budget``, deeper inside ones the rest (each set kept whole when it fits);
    farther outside ones are dropped (no member may reach them). The indicator is the voxel's
    (``blur`` = 0) or, when ``blur`` > 0, whether the point lies inside the sub-voxel surface of
    :func:`smooth_indicator`. Returns ``points (P, d)``, ``inside (P,)`` bool, ``weights (P,)``.
    """
    rng = np.random.default_rng(seed)
    sd = signed_distance(mask, h)
    near = np.abs(sd) <= band
    deep = sd > band
    rate = np.where(near, min(1.0, 0.75 * budget / max(near.sum(), 1)),
                    np.where(deep, min(1.0, 0.25 * budget / max(deep.sum(), 1)), 0.0))
    idx = np.argwhere(rng.random(mask.shape) < rate)
    weights = h ** mask.ndim / rate[tuple(idx.T)]
    points = origin + (idx + rng.random(idx.shape)) * h
    inside = mask[tuple(idx.T)] if blur <= 0 else smooth_indicator(mask, h, origin, blur)._at(points) > 0.5
    return points, inside, weights


class _Field:
    """Trilinear interpolation of a grid field, and its gradient (central differences of the
    interpolant over a thousandth of a voxel: exact inside a cell), at points ``(m, d)``."""

    def __init__(self, values: np.ndarray, h: float, origin: np.ndarray):
        self.values, self.h, self.origin = values, h, np.asarray(origin, float)

    def _at(self, x):
        return ndimage.map_coordinates(self.values, ((x - self.origin) / self.h - 0.5).T, order=1, mode="nearest")

    def __call__(self, x: np.ndarray):
        step = 1e-3 * self.h
        grad = np.stack([(self._at(x + step * e) - self._at(x - step * e)) / (2 * step)
                         for e in np.eye(x.shape[1])], -1)
        return self._at(x), grad


def union_depth_argmax(points: np.ndarray, centres: np.ndarray, radii: np.ndarray, chunk: int = 20_000):
    """``phi = max_i (r_i - |x - c_i|)`` ``(P,)``, the member attaining it ``(P,)`` and the unit
    vector from that member's centre to the point ``(P, d)``."""
    phi = np.empty(len(points))
    arg = np.empty(len(points), int)
    c2 = (centres ** 2).sum(1)
    for k in range(0, len(points), chunk):
        p = points[k:k + chunk]
        d2 = (p ** 2).sum(1)[:, None] - 2 * p @ centres.T + c2[None]
        v = radii[None] - np.sqrt(np.maximum(d2, 0.0))
        a = np.argmax(v, axis=1)
        arg[k:k + chunk] = a
        phi[k:k + chunk] = v[np.arange(len(p)), a]
    diff = points - centres[arg]
    unit = diff / np.maximum(np.linalg.norm(diff, axis=1), 1e-12)[:, None]
    return phi, arg, unit


@dataclass
class Problem:
    """What :func:`objective` needs: sample points and the grain's reference moments.

    Attributes
    ----------
    c0 : (n, d) start centres; scale : length unit of the variables (the equivalent radius).
    points : (P, d); target : (P,) bool, inside the grain; weights : (P,) volume per point.
    field : signed distance to the grain's surface at any point.
    max_protrusion : float; r_min : float (physical).
    centroid : (d,) reference centroid; volume : float; second : (d, d) reference central
        second moment ``int (x - centroid)(x - centroid)^T dV``.
    moments : float, weight of the moment terms; penalty : float, weight of containment.
    """

    c0: np.ndarray
    scale: float
    points: np.ndarray
    target: np.ndarray
    weights: np.ndarray
    field: "_Field"
    max_protrusion: float
    centroid: np.ndarray
    volume: float
    second: np.ndarray
    moments: float = 50.0
    penalty: float = 1e3


def objective(x: np.ndarray, pb: Problem, eps: float):
    """Loss and its gradient with respect to ``x = [(c - c0) / scale, r / scale]``.

    Loss: smoothed symmetric-difference volume over the reference volume, plus ``moments`` times
    the squared relative errors of the smoothed union's volume, first moment (about the reference
    centroid, over volume times scale) and second moment (Frobenius, relative), plus the
    containment penalty ``penalty * sum((excess / scale)^2)``.
    """
    n, d = pb.c0.shape
    c = pb.c0 + x[:n * d].reshape(n, d) * pb.scale
    r = x[n * d:] * pb.scale
    phi, arg, unit = union_depth_argmax(pb.points, c, r)
    u = 0.5 * (1 + np.tanh(phi / (2 * eps)))  # sigmoid(phi / eps), overflow-free
    w, vr = pb.weights, pb.volume
    y = pb.points - pb.centroid
    wu = w * u
    dv = wu.sum() - vr
    f = wu @ y
    ds = (y * wu[:, None]).T @ y - pb.second
    ms = float(np.sum(pb.second ** 2))
    fl = vr * pb.scale
    loss = float(np.sum(w * np.where(pb.target, 1 - u, u))) / vr
    loss += pb.moments * ((dv / vr) ** 2 + float(f @ f) / fl ** 2 + float(np.sum(ds ** 2)) / ms)
    dl_du = (np.where(pb.target, -w, w) / vr
             + pb.moments * 2 * w * (dv / vr ** 2 + y @ f / fl ** 2 + np.einsum("pa,ab,pb->p", y, ds, y) / ms))
    g = dl_du * u * (1 - u) / eps  # d loss / d phi
    grad_r = np.bincount(arg, weights=g, minlength=n)
    grad_c = np.stack([np.bincount(arg, weights=g * unit[:, k], minlength=n) for k in range(d)], -1)
    sd, dsd = pb.field(c)
    excess = np.maximum(r - sd - pb.max_protrusion, 0.0) / pb.scale
    loss += pb.penalty * float(np.sum(excess ** 2))
    grad_r += pb.penalty * 2 * excess / pb.scale
    grad_c -= (pb.penalty * 2 * excess / pb.scale)[:, None] * dsd
    return loss, np.concatenate([grad_c.ravel(), grad_r]) * pb.scale


def scores(centres, radii, mask, h, origin, ref_volume, ref_principal, seed=0, blur: float = 0.0) -> np.ndarray:
    """Volume error, principal-inertia error (exact union, relative standard error 1e-3) and
    1 - IoU, ``(3,)``: with the grid's voxels (``blur`` = 0), or, when ``blur`` > 0, with the
    sub-voxel surface of :func:`smooth_indicator` at the centres of a grid twice as fine."""
    mass = sphere_union.mass_properties(centres, radii, rel_tol=1e-3, seed=seed)
    w = np.sort(np.linalg.eigvalsh(mass["inertia"]))
    if blur > 0:
        m2 = np.pad(mask, 2)
        o2 = np.asarray(origin, float) - 2 * h
        pts = o2 + (np.argwhere(np.ones(tuple(2 * k for k in m2.shape), bool)) + 0.5) * (h / 2)
        m = smooth_indicator(m2, h, o2, blur)._at(pts) > 0.5
    else:
        pts = origin + (np.argwhere(np.ones_like(mask)) + 0.5) * h
        m = mask.ravel()
    inside = sphere_union.coverage_count(pts, centres, radii) > 0
    iou = np.count_nonzero(inside & m) / np.count_nonzero(inside | m)
    return np.array([abs(mass["volume"] - ref_volume) / ref_volume,
                     float(np.max(np.abs(w - ref_principal) / ref_principal)), 1 - iou])


def accept(start: np.ndarray, refined: np.ndarray, floor: float = 2e-3) -> bool:
    """Whether the refined clump is no worse than its start: a smaller 1 - IoU, and volume and
    inertia errors each no larger than the start's or than ``floor`` (0.2 %: twice the relative
    standard error to which the union's mass properties are sampled)."""
    return bool(refined[2] <= start[2] and np.all(refined[:2] <= np.maximum(start[:2], floor)))


def trim_volume(centres, radii, ref_volume, r_min, cap, seed=0, rel_tol=1e-3) -> np.ndarray:
    """Radii grown (or shrunk) by one common amount so that the union's exact volume matches
    ``ref_volume``: one secant step on ``V(delta)``, within ``[r_min, cap]`` per member.

    The smoothed objective leaves a volume error of a few tenths of a percent (the sigmoid's
    curvature bias and the voxel grid); this step removes it at a cost of two mass evaluations.
    """
    def volume(delta):
        return sphere_union.mass_properties(centres, np.clip(radii + delta, r_min, cap), rel_tol, seed)["volume"]
    v0 = volume(0.0)
    probe = 1e-3 * float(np.median(radii))
    slope = (volume(probe) - v0) / probe  # the union's surface area
    delta = (ref_volume - v0) / slope if slope > 0 else 0.0
    return np.clip(radii + delta, r_min, cap)


def refine(centres: np.ndarray, radii: np.ndarray, mask: np.ndarray, h: float, origin: np.ndarray,
           ref_volume: float, ref_inertia: np.ndarray, r_min: float, max_protrusion: float, seed: int = 0,
           budget: int | str | None = None, max_iter: int = 40, moments: float = 50.0,
           blur: float = 0.0) -> dict[str, object]:
    """Refine a 3D clump (see the module docstring).

    Parameters
    ----------
    centres : (n, 3) start centres; radii : (n,) start radii (physical units).
    mask : (nx, ny, nz) bool grid of the grain; h : voxel size; origin : grid corner.
    ref_volume : float; ref_inertia : (3, 3), unit density, about the centroid.
    r_min : float, smallest radius allowed (physical).
    max_protrusion : float, largest reach of a member beyond the grain (physical).
    seed : int, seeds the sample points.
    budget : int or "band", sample points (about; default :func:`default_budget` of n; "band":
        :func:`whole_band_budget`); max_iter : L-BFGS-B iterations per stage.
    moments : float, weight of the volume and moment terms of the objective (:class:`Problem`).
    blur : float, voxels: 0 (default) fits (and scores) the grid's voxels; > 0 the sub-voxel
        surface of :func:`smooth_indicator` (:func:`sample_points`, :func:`scores`). ``blur=1`` with
        ``budget="band"`` measured better on the ellipsoid, the cube and an angular grain at N = 50
        (results/clumps/ellipsoid_plateau.md) but costs up to ten times as much (the cube: 204 s
        against 22 s) and is not the default until the peer comparison and the studies' library
        are remade and measured with it.

    Returns
    -------
    dict: ``centres``, ``radii``, ``refined`` (bool: the refined clump was kept), ``scores_start``
    and ``scores_refined`` (volume error, inertia error, 1 - IoU on the grid, see :func:`scores`).
    """
    c0, r0 = np.asarray(centres, float), np.asarray(radii, float)
    n, d = c0.shape
    ref_principal = np.sort(np.linalg.eigvalsh(ref_inertia))
    start = scores(c0, r0, mask, h, origin, ref_volume, ref_principal, seed, blur)
    pad = int(np.ceil((max_protrusion + 4 * h) / h)) + 2
    m = np.pad(mask, pad)
    o = np.asarray(origin, float) - pad * h
    band = max_protrusion + 2 * h
    budget = (default_budget(n) if budget is None else whole_band_budget(m, h, band, n) if budget == "band"
              else budget)
    points, target, weights = sample_points(m, h, o, band, budget, seed, blur)
    cells = o + (np.argwhere(m) + 0.5) * h
    centroid = cells.mean(0)
    second = np.trace(ref_inertia) / 2 * np.eye(d) - ref_inertia
    scale = (3 * ref_volume / (4 * np.pi)) ** (1 / 3)
    pb = Problem(c0, scale, points, target, weights, _Field(signed_distance(m, h), h, o), max_protrusion,
                 centroid, ref_volume, second, moments)
    lo, hi = (o - c0) / scale, (o + np.array(m.shape) * h - c0) / scale
    bounds = [(lo[i, k], hi[i, k]) for i in range(n) for k in range(d)] + [(r_min / scale, None)] * n
    x = np.concatenate([np.zeros(n * d), r0 / scale])
    for eps in EPS_STAGES:
        x = optimize.minimize(objective, x, args=(pb, eps * h), jac=True, method="L-BFGS-B", bounds=bounds,
                              options={"maxiter": max_iter}).x
    c = c0 + x[:n * d].reshape(n, d) * scale
    cap = pb.field(c)[0] + max_protrusion
    r = np.minimum(x[n * d:] * scale, cap)
    bad = r < r_min  # a centre pushed to the surface: that member keeps its start
    c[bad], r[bad] = c0[bad], r0[bad]
    cap[bad] = np.inf
    r = trim_volume(c, r, ref_volume, r_min, cap, seed)
    end = scores(c, r, mask, h, origin, ref_volume, ref_principal, seed, blur)
    kept = accept(start, end)
    return {"centres": c if kept else c0, "radii": r if kept else r0, "refined": kept,
            "scores_start": start, "scores_refined": end}
