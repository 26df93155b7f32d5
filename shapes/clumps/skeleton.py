"""Skeletonisation of a voxel (3D) or pixel (2D) grain into overlapping spheres (discs): ODEC.

Method (seed 1's skeletonisation, docs/methods.md#81-skeleton-method), in 2D and 3D alike:

1. Euclidean distance transform of the grain; the inscribed radius at a voxel centre is
   ``rho = EDT - h/2`` (the boundary lies half a voxel beyond the last inside centre).
2. Skeleton by thinning (``skimage.morphology.skeletonize``: Lee et al. 1994 in 3D, Zhang & Suen
   in 2D); spurs are pruned: a branch from an end point to a junction shorter than ``prune`` times
   the junction's inscribed radius lies inside the junction's ball and carries no shape.
3. Candidates: maximal inscribed balls centred on the skeleton voxels (radius rho), at least
   ``r_min`` (times the equivalent radius); skeleton end points are candidates like any other and
   carry the corners.
4. Greedy selection by newly covered volume (lazy greedy, exact because coverage is
   submodular), a candidate being refused within ``spacing`` times the smaller radius of a member.
   The greedy order is kept, so every prefix is the best clump of that size this method gives.
5. Uniform inflation: all radii grow by the same ``delta`` (0 <= delta <= ``protrusion`` times the
   equivalent diameter), chosen to maximise the voxel IoU with the grain. Inscribed balls alone
   always miss the volume between them; the inflation closes most of that gap while bounding how far
   any member protrudes beyond the grain (about delta + h/2).
6. Size: ``n_spheres`` members, or the fewest whose volume and principal-inertia errors (on the
   grid, against the grain's reference properties) are both within ``tolerance``.
7. Refinement (3D, on unless ``refine`` is False): every centre and radius adjusted to minimise the
   volume between union and grain, under r_min and the same protrusion cap (:mod:`refine`); the
   refined clump is kept only if no worse than step 6's on volume error, inertia error and IoU.
   Sizing by ``tolerance`` is done on step 6's errors, so refinement can only bring them lower.

Everything is in the grid's physical units; centres are returned in the input's frame.
"""
from __future__ import annotations

import heapq
from dataclasses import asdict, dataclass

import numpy as np
from scipy import ndimage
from scipy.spatial import cKDTree


class ClumpError(ValueError):
    """A clump request that cannot be met (names the grain and the limit)."""


@dataclass(frozen=True)
class ClumpSettings:
    """Parameters of the clump generators (lengths relative to the grain's equivalent radius).

    Attributes
    ----------
    n_spheres : int or None
        Members wanted (exactly this many, unless the grain is covered sooner).
    tolerance : float or None
        Alternatively: the largest volume and principal-inertia error accepted (relative).
    r_min : float
        Smallest member radius over the equivalent radius (sets the stable time step).
    spacing : float
        Smallest centre distance over the smaller of the two radii.
    protrusion : float
        Largest inflation over the equivalent diameter (members never protrude further than this
        plus half a voxel).
    resolution : int
        Voxels along the grain's longest side.
    prune : float
        Spur length, in junction radii, below which a skeleton branch is pruned.
    max_spheres : int
        Cap of the greedy sequence (and of ``tolerance`` searches).
    refine : bool
        Whether to refine the placed clump (3D only; :mod:`refine`).
    seed : int
        Seed of the refinement's sample points.
    flat_share : float
        Flat-face rule (3D; off at 0): on a grain with detected flat faces (:func:`flat.detect_planes`),
        this share of the members is chosen, after the rest, from balls tangent to the faces from
        inside (face lattices and edge rows, :func:`flat.tangent_candidates`) by newly covered volume.
    flat_sagitta : float
        The rule's lattice spacing: dimples between neighbouring tangent balls at most this
        fraction of their radius (:func:`flat.lattice_spacing`).
    flat_radii : tuple of float
        The tangent balls' radii, in units of ``r_min`` (times the equivalent radius).
    """

    n_spheres: int | None = None
    tolerance: float | None = None
    r_min: float = 0.1
    spacing: float = 0.3
    protrusion: float = 0.05
    resolution: int = 64
    prune: float = 1.0
    max_spheres: int = 200
    refine: bool = True
    seed: int = 0
    flat_share: float = 0.0
    flat_sagitta: float = 0.2
    flat_radii: tuple = (1.0, 1.5, 2.0)

    def as_dict(self):
        return asdict(self)

    def validate(self, name=None):
        if (self.n_spheres is None) == (self.tolerance is None):
            raise ClumpError(f"{name}: ask for either n_spheres or tolerance, not {'both' if self.n_spheres else 'neither'}")
        if self.n_spheres is not None and self.n_spheres < 1:
            raise ClumpError(f"{name}: n_spheres must be at least 1, got {self.n_spheres}")
        if self.tolerance is not None and not 0 < self.tolerance < 1:
            raise ClumpError(f"{name}: tolerance must be in (0, 1), got {self.tolerance}")


def inscribed_radius(mask: np.ndarray, h: float) -> np.ndarray:
    """Radius of the largest ball centred at each voxel centre inside the grain (0 outside)."""
    return np.where(mask, ndimage.distance_transform_edt(mask) * h - h / 2, 0.0)


def _neighbour_offsets(ndim: int) -> np.ndarray:
    g = np.array(np.meshgrid(*[[-1, 0, 1]] * ndim, indexing="ij")).reshape(ndim, -1).T
    return g[np.any(g != 0, axis=1)]


def pruned_skeleton(mask: np.ndarray, rho: np.ndarray, h: float, prune: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """Thinning skeleton voxels ``(S, ndim)`` after spur pruning, and a flag ``(S,)`` for end points.

    A branch from an end point e to its junction j is a spur, and is removed, when e's ball lies
    (within ``prune`` voxels) inside j's: ``|e - j| + rho(e) <= rho(j) + prune h``. True medial
    branches end in maximal balls, which no other ball contains, so they survive.
    """
    from skimage.morphology import skeletonize
    skel = skeletonize(mask).astype(bool)
    offs = _neighbour_offsets(mask.ndim)
    for _ in range(5):
        pts = np.argwhere(skel)
        index = {tuple(p): k for k, p in enumerate(pts)}
        nbrs = [[index[q] for q in map(tuple, p + offs) if q in index] for p in pts]
        deg = np.array([len(n) for n in nbrs])
        removed = False
        for e in np.flatnonzero(deg == 1):
            path, prev, cur = [e], -1, e
            while deg[cur] <= 2:
                nxt = [n for n in nbrs[cur] if n != prev]
                if not nxt:
                    break
                prev, cur = cur, nxt[0]
                if deg[cur] <= 2:
                    path.append(cur)
            if deg[cur] >= 3:
                reach = np.linalg.norm(pts[e] - pts[cur]) * h + rho[tuple(pts[e])]
                if reach <= rho[tuple(pts[cur])] + prune * h:
                    skel[tuple(pts[path].T)] = False
                    removed = True
        if not removed:
            break
    pts = np.argwhere(skel)
    index = {tuple(p): k for k, p in enumerate(pts)}
    deg = np.array([sum(tuple(q) in index for q in p + offs) for p in pts], int)
    return pts, deg <= 1


def maximal_ball_centres(mask: np.ndarray, rho: np.ndarray, h: float) -> np.ndarray:
    """Voxels whose inscribed ball no neighbour's ball contains (centres of maximal balls),
    ``(C, ndim)``: a discrete medial axis, surfaces included (they reach edges and corners that
    a thinning curve skeleton misses, e.g. on a cube)."""
    contained = np.zeros(mask.shape, bool)
    pad = np.pad(rho, 1, constant_values=0.0)
    for off in _neighbour_offsets(mask.ndim):
        sl = tuple(slice(1 + o, 1 + o + n) for o, n in zip(off, mask.shape))
        contained |= pad[sl] >= rho + np.linalg.norm(off) * h - 1e-12 * h
    return np.argwhere(mask & ~contained)


def greedy_order(centres: np.ndarray, radii: np.ndarray, targets: np.ndarray, spacing: float, max_n: int):
    """Lazy greedy selection of balls by newly covered target points.

    Parameters
    ----------
    centres : (C, d) candidate centres; radii : (C,)
    targets : (T, d) points to cover (inside voxel centres, possibly subsampled).
    spacing : float, minimum centre distance over the smaller radius.
    max_n : int

    Returns
    -------
    (n,) int array: chosen candidates in order of selection.

    Notes
    -----
    The gains of all candidates can only fall as members are added (coverage is submodular), so
    a candidate whose recomputed gain still tops the queue is the true best: each round
    recomputes only a few gains, counted in C (``return_length``) against a k-d tree of the
    still-uncovered targets, rebuilt after each selection.
    """
    uncovered = np.ones(len(targets), bool)
    tree = cKDTree(targets)
    gains = tree.query_ball_point(centres, radii, return_length=True)
    heap = [(-int(g), k) for k, g in enumerate(gains)]
    heapq.heapify(heap)
    chosen: list[int] = []
    while heap and len(chosen) < max_n:
        _, k = heapq.heappop(heap)
        if chosen:
            d = np.linalg.norm(centres[chosen] - centres[k], axis=1)
            if np.any(d < spacing * np.minimum(radii[chosen], radii[k])):
                continue
        gain = int(tree.query_ball_point(centres[k], radii[k], return_length=True)) if tree is not None else 0
        if gain == 0:
            continue
        if heap and gain < -heap[0][0]:
            heapq.heappush(heap, (-gain, k))  # stale bound: re-queue with the true gain
            continue
        chosen.append(k)
        live = np.flatnonzero(uncovered)
        hit = np.asarray(cKDTree(targets[live]).query_ball_point(centres[k], radii[k]), int)
        uncovered[live[hit]] = False
        rest = targets[uncovered]
        tree = cKDTree(rest) if len(rest) else None
    return np.array(chosen, int)


def union_depth(points: np.ndarray, centres: np.ndarray, radii: np.ndarray) -> np.ndarray:
    """``max_i (r_i - |x - c_i|)`` for every point: >= 0 inside the union (the depth below its
    surface for the deepest member), ``(P,)``; growing all radii by delta adds delta."""
    out = np.full(len(points), -np.inf)
    for c, r in zip(centres, radii):
        np.maximum(out, r - np.linalg.norm(points - c, axis=1), out=out)
    return out


def _principal(second: np.ndarray) -> np.ndarray:
    inertia = np.trace(second) * np.eye(len(second)) - second if len(second) == 3 else np.array([[np.trace(second)]])
    return np.sort(np.linalg.eigvalsh(inertia))


def grid_errors(depth: np.ndarray, mask_flat: np.ndarray, points: np.ndarray, cell: float, ref_volume: float,
                ref_principal: np.ndarray, deltas: np.ndarray):
    """For each inflation delta: IoU with the mask, volume error and principal-inertia error of the
    union on the grid (reference properties exact). Returns three arrays of len(deltas)."""
    order = np.argsort(-depth)
    d_sorted = depth[order]
    in_mask = mask_flat[order]
    cum_in = np.concatenate([[0], np.cumsum(in_mask)])
    n_mask = int(mask_flat.sum())
    counts = np.searchsorted(-d_sorted, deltas, side="right")  # points with depth >= -delta
    iou = cum_in[counts] / (n_mask + counts - cum_in[counts])
    vol_err, in_err = np.empty(len(deltas)), np.empty(len(deltas))
    p = points[order]
    cum1 = np.concatenate([np.zeros((1, p.shape[1])), np.cumsum(p, axis=0)])
    cum2 = np.concatenate([np.zeros((1, p.shape[1], p.shape[1])), np.cumsum(p[:, :, None] * p[:, None, :], axis=0)])
    for k, n in enumerate(counts):
        v = n * cell
        vol_err[k] = abs(v - ref_volume) / ref_volume
        if n == 0:
            in_err[k] = 1.0
            continue
        cen = cum1[n] / n
        second = (cum2[n] - n * np.outer(cen, cen)) * cell
        in_err[k] = np.max(np.abs(_principal(second) - ref_principal) / ref_principal)
    return iou, vol_err, in_err


def skeleton_clump(mask: np.ndarray, h: float, origin: np.ndarray, ref_volume: float, ref_inertia: np.ndarray,
                   settings: ClumpSettings, name: str = "grain") -> dict[str, object]:
    """Clump of a grain given on a grid, by skeletonisation (see the module docstring).

    Parameters
    ----------
    mask : (nx, ny[, nz]) bool grid of the grain; h : voxel size; origin : grid corner.
    ref_volume : float, the grain's volume (area in 2D); ref_inertia : (3, 3) (or (1, 1) polar) at
        unit density, about its centroid.
    settings : ClumpSettings

    Returns
    -------
    dict: ``centres`` (n, d), ``radii`` (n,), ``delta`` (inflation), ``grid_iou``,
    ``grid_volume_error``, ``grid_inertia_error`` (after refinement: the union's exact volume and
    inertia errors, and the IoU on the grid), ``n_candidates``, ``refined`` (bool).

    Raises
    ------
    ClumpError
        No candidate as large as r_min, or a tolerance not met within max_spheres.
    """
    settings.validate(name)
    d = mask.ndim
    r_eq = (ref_volume / np.pi) ** 0.5 if d == 2 else (3 * ref_volume / (4 * np.pi)) ** (1 / 3)
    rho = inscribed_radius(mask, h)
    skel, _ = pruned_skeleton(mask, rho, h, settings.prune)
    cand = np.unique(np.vstack([skel, maximal_ball_centres(mask, rho, h)]), axis=0)
    cand = cand[rho[tuple(cand.T)] >= settings.r_min * r_eq]
    if len(cand) == 0:
        raise ClumpError(f"{name}: no inscribed ball on the skeleton reaches r_min = {settings.r_min} r_eq "
                         f"(largest: {rho.max() / r_eq:.3f} r_eq); lower r_min or raise the resolution")
    centres = origin + (cand + 0.5) * h
    radii = rho[tuple(cand.T)]
    inside = np.argwhere(mask)
    inside = inside[np.all(inside % 2 == 0, axis=1)] if len(inside) > 20_000 else inside  # stride 2: ranking only
    targets = origin + (inside + 0.5) * h
    cap = settings.n_spheres or settings.max_spheres
    centres, radii = _ordered_members(centres, radii, targets, rho, mask, h, origin, settings, r_eq, cap)
    out = _size_and_inflate(centres, radii, mask, h, origin, ref_volume, ref_inertia, settings, name,
                            r_eq, n_candidates=len(cand))
    out["refined"] = False
    if settings.refine and d == 3:
        from .refine import refine
        res = refine(out["centres"], out["radii"], mask, h, origin, ref_volume, ref_inertia, settings.r_min * r_eq,
                     settings.protrusion * 2 * r_eq, settings.seed)
        kept = res["scores_refined"] if res["refined"] else res["scores_start"]
        out.update(centres=res["centres"], radii=res["radii"], refined=res["refined"], grid_volume_error=kept[0],
                   grid_inertia_error=kept[1], grid_iou=1 - kept[2])
    return out


def _ordered_members(centres, radii, targets, rho, mask, h, origin, settings, r_eq, cap):
    """The greedy sequence of members, ``(n, d)`` centres and ``(n,)`` radii: skeleton candidates
    alone, or, under the flat-face rule (``settings.flat_share`` > 0, a 3D grain with detected flat
    faces), the first ``(1 - flat_share) cap`` from them and the rest from the faces' tangent balls,
    by the volume the first left uncovered."""
    planes = []
    if settings.flat_share > 0 and mask.ndim == 3:
        from . import flat
        planes = flat.detect_planes(mask, h, origin)
    if not planes:
        order = greedy_order(centres, radii, targets, settings.spacing, cap)
        return centres[order], radii[order]
    n_core = max(1, int(round((1 - settings.flat_share) * cap)))
    core = greedy_order(centres, radii, targets, settings.spacing, n_core)
    c, r = centres[core], radii[core]
    left = targets[union_depth(targets, c, r) < 0]
    tc, tr = flat.tangent_candidates(planes, rho, h, origin, [f * settings.r_min * r_eq for f in settings.flat_radii],
                                     settings.flat_sagitta)
    shell = greedy_order(tc, tr, left, settings.spacing, cap - len(core)) if len(left) and len(tr) else []
    return np.vstack([c, tc[shell]]), np.concatenate([r, tr[shell]])


def _size_and_inflate(centres, radii, mask, h, origin, ref_volume, ref_inertia, settings, name, r_eq, **extra):
    """Pick the clump size (n_spheres, or the fewest meeting the tolerance) and the inflation."""
    d = mask.ndim
    pad = int(np.ceil(settings.protrusion * 2 * r_eq / h)) + 1
    m = np.pad(mask, pad)
    o = origin - pad * h
    pts = o + (np.argwhere(np.ones_like(m)) + 0.5) * h
    flat = m.ravel()
    ref_principal = np.sort(np.linalg.eigvalsh(ref_inertia)) if d == 3 else np.array([np.trace(ref_inertia)])
    deltas = np.linspace(0.0, settings.protrusion * 2 * r_eq, 41)
    cell = h ** d
    depth = np.full(len(pts), -np.inf)
    best = None
    for n in range(1, len(radii) + 1):
        np.maximum(depth, radii[n - 1] - np.linalg.norm(pts - centres[n - 1], axis=1), out=depth)
        if settings.n_spheres is not None and n < min(settings.n_spheres, len(radii)):
            continue
        iou, verr, ierr = grid_errors(depth, flat, pts, cell, ref_volume, ref_principal, deltas)
        k = int(np.argmax(iou))
        best = {"n": n, "delta": float(deltas[k]), "grid_iou": float(iou[k]),
                "grid_volume_error": float(verr[k]), "grid_inertia_error": float(ierr[k])}
        if settings.n_spheres is not None or max(verr[k], ierr[k]) <= settings.tolerance:
            break
    else:
        if settings.tolerance is not None:
            raise ClumpError(f"{name}: tolerance {settings.tolerance} not met with {len(radii)} spheres "
                             f"(best: volume error {best['grid_volume_error']:.4f}, inertia error "
                             f"{best['grid_inertia_error']:.4f}); raise the tolerance, max_spheres or the resolution, "
                             "or lower r_min")
    n = best.pop("n")
    return {"centres": centres[:n], "radii": radii[:n] + best["delta"], **best, **extra}
