"""Flat faces of a grain: detection from its voxels, where a clump's error sits, and the lattice rule.

1. :func:`detect_planes` finds the planar patches of a voxel grain's surface: surface voxels with
   their normals (gradient of the Gaussian-smoothed indicator), grouped greedily by normal (within
   ``angle_tol``) and offset (within ``offset_tol`` voxels); a group is a flat face when its area is
   at least ``min_area`` of the surface. The plane is ``n . x = d`` with ``n`` the outward unit
   normal and ``d`` the boundary's offset (half a voxel beyond the last inside centres).
2. :func:`region_counts` classifies points by how many detected planes lie within a width ``w``
   (0 interior, 1 face, 2 edge, 3 or more corner; for a convex polyhedral grain, as the cube and the
   box, this is the distance to the nearest face, edge and vertex), :func:`error_by_region` splits
   the grain's volume, the missing volume (grain not covered) and the extra volume (union outside the
   grain) by region on the grid of :func:`fidelity.iou`, so the regions' shares add up to the
   reported ``1 - IoU``, and :func:`members_by_region` classes each member by the planes it touches.
3. :func:`lattice_spacing` and :func:`sagitta`: spheres of radius r tangent to a plane from inside,
   on a square lattice of spacing s, leave dimples of depth ``r - sqrt(r^2 - s^2 / 2)`` (cell
   centre) between them; along an edge, a row at spacing s leaves ``r - sqrt(r^2 - s^2 / 4)``.
   The spacing is chosen so the dimple is at most a stated fraction of r (:func:`face_lattice`).

Lengths are in the grain's units unless stated.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

#: Region names by the number of detected planes within the width (3 stands for 3 or more).
REGIONS = ("interior", "face", "edge", "corner")


@dataclass(frozen=True)
class Plane:
    """A flat face: outward unit normal ``normal`` (3,), offset ``offset`` (``normal . x = offset``
    on the face), ``area`` (grain units squared) and ``rms`` (RMS distance of its voxels to the plane)."""

    normal: np.ndarray
    offset: float
    area: float
    rms: float

    def depth(self, x: np.ndarray) -> np.ndarray:
        """Distance below the plane, ``offset - normal . x`` (> 0 on the grain's side), ``(P,)``."""
        return self.offset - np.asarray(x, float) @ self.normal


def surface_normals(mask: np.ndarray, h: float, origin: np.ndarray, sigma: float = 1.0):
    """Centres ``(S, 3)`` and outward unit normals ``(S, 3)`` of the surface voxels (inside voxels
    with an outside face neighbour); normals from the gradient of the indicator smoothed over
    ``sigma`` voxels."""
    surf = mask & ~ndimage.binary_erosion(mask, border_value=0)
    idx = np.argwhere(surf)
    smooth = ndimage.gaussian_filter(mask.astype(float), sigma)
    grad = np.stack([g[tuple(idx.T)] for g in np.gradient(smooth)], -1)
    n = -grad / np.maximum(np.linalg.norm(grad, axis=1), 1e-12)[:, None]
    return np.asarray(origin, float) + (idx + 0.5) * h, n


def detect_planes(mask: np.ndarray, h: float, origin: np.ndarray, angle_tol: float = 5.0, offset_tol: float = 1.0,
                  min_area: float = 0.02, max_planes: int = 64) -> list[Plane]:
    """Flat faces of a voxel grain (see the module docstring).

    Parameters
    ----------
    mask : (nx, ny, nz) bool grid, voxel centres ``origin + (idx + 0.5) h``; h : voxel size.
    angle_tol : float, degrees between a voxel's normal and the face's.
    offset_tol : float, voxels between a voxel centre and the face's plane (less half a voxel).
    min_area : float, smallest face area over the grain's surface area.
    max_planes : int

    Returns
    -------
    list of Plane, largest first.
    """
    x, n = surface_normals(mask, h, origin)
    cos_tol = np.cos(np.radians(angle_tol))
    free = np.ones(len(x), bool)
    planes = []
    total = len(x)
    while free.sum() >= min_area * total and len(planes) < max_planes:
        live = np.flatnonzero(free)
        probe = live[:: max(1, len(live) // 400)]  # deterministic subset of seeds
        support = (n[probe] @ n[live].T > cos_tol).sum(1)
        k = probe[int(np.argmax(support))]
        group = live[n[live] @ n[k] > cos_tol]
        normal = n[group].mean(0)
        normal /= np.linalg.norm(normal)
        centre_offset = float(np.median(x[group] @ normal))
        on = group[np.abs(x[group] @ normal - centre_offset) <= offset_tol * h]
        free[group] = False  # a normal's seeds are used once, on the plane or not
        if len(on) < min_area * total:
            continue
        normal = n[on].mean(0)
        normal /= np.linalg.norm(normal)
        dist = x[on] @ normal
        planes.append(Plane(normal, float(np.mean(dist) + h / 2), len(on) * h * h * float(np.abs(normal).max()),
                            float(np.std(dist))))
    return sorted(planes, key=lambda p: -p.area)


def region_counts(points: np.ndarray, planes: list[Plane], width: float) -> np.ndarray:
    """Number of planes within ``width`` of each point, capped at 3 (index into :data:`REGIONS`), ``(P,)``.
    Points outside the grain count the planes they are beyond as near."""
    if not planes:
        return np.zeros(len(points), int)
    near = np.stack([p.depth(points) < width for p in planes], -1)
    return np.minimum(near.sum(1), 3)


def error_by_region(points: np.ndarray, grain: np.ndarray, union: np.ndarray, planes: list[Plane], width: float,
                    cell: float) -> list[dict]:
    """Volume of each region, and the missing and extra volume in it, over the grain's volume.

    Parameters
    ----------
    points : (P, 3) cell centres; grain, union : (P,) bool (:func:`fidelity.iou_grid`).
    planes : the grain's flat faces; width : float, the regions' band (grain units).
    cell : float, the volume of one cell.

    Returns
    -------
    list of dict, one per region: ``region``, ``volume`` (grain volume in it), ``missing``,
    ``extra``, ``share`` (of the symmetric difference), all but ``share`` over the grain's volume.
    """
    reg = region_counts(points, planes, width)
    vol = grain.sum() * cell
    diff = (grain != union).sum()
    rows = []
    for k, name in enumerate(REGIONS):
        r = reg == k
        rows.append({"region": name, "volume": (grain & r).sum() * cell / vol,
                     "missing": (grain & ~union & r).sum() * cell / vol,
                     "extra": (union & ~grain & r).sum() * cell / vol,
                     "share": ((grain != union) & r).sum() / max(diff, 1)})
    return rows


def members_by_region(centres: np.ndarray, radii: np.ndarray, planes: list[Plane], tol: float) -> np.ndarray:
    """Number of planes each member reaches within ``tol`` (``depth(c) - r <= tol``), capped at 3, ``(n,)``."""
    if not planes:
        return np.zeros(len(radii), int)
    gap = np.stack([p.depth(centres) - radii for p in planes], -1)
    return np.minimum((gap <= tol).sum(1), 3)


def sagitta(r, s, edge: bool = False):
    """Depth of the dimple left between spheres of radius r tangent to a plane from inside, on a
    square lattice of spacing s (at a cell's centre), or in a row along an edge (``edge``, midway),
    in r's units; ``r`` where the spheres do not meet (``s`` too large)."""
    r, s = np.asarray(r, float), np.asarray(s, float)
    half2 = s * s / (4 if edge else 2)
    return np.where(half2 < r * r, r - np.sqrt(np.maximum(r * r - half2, 0.0)), r)


def lattice_spacing(r, fraction: float, edge: bool = False):
    """Largest spacing whose :func:`sagitta` is at most ``fraction`` of r (0 < fraction < 1):
    ``s = sqrt(k (2 f - f^2)) r`` with k = 2 on a square lattice, 4 in a row."""
    if not 0 < fraction < 1:
        raise ValueError(f"the sagitta fraction must be in (0, 1), got {fraction}")
    return np.sqrt((4 if edge else 2) * (2 * fraction - fraction ** 2)) * np.asarray(r, float)


def _inside_ball(centres: np.ndarray, r: float, rho: np.ndarray, h: float, origin: np.ndarray) -> np.ndarray:
    """Whether each ball of radius r centred at ``centres`` (m, 3) lies inside the grain to within
    a voxel: its centre's voxel has an inscribed radius ``rho`` of at least ``r - h``, ``(m,)``."""
    idx = np.floor((centres - origin) / h).astype(int)
    ok = np.all((idx >= 0) & (idx < rho.shape), axis=1)
    out = np.zeros(len(centres), bool)
    out[ok] = rho[tuple(idx[ok].T)] >= r - h
    return out


def _basis(normal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors completing ``normal`` to an orthonormal frame."""
    a = np.eye(3)[int(np.argmin(np.abs(normal)))]
    u = np.cross(normal, a)
    u /= np.linalg.norm(u)
    return u, np.cross(normal, u)


def face_lattice(plane: Plane, r: float, fraction: float, extent: float, centre: np.ndarray) -> np.ndarray:
    """Centres ``(m, 3)`` of spheres of radius r tangent to ``plane`` from inside, on a square
    lattice of :func:`lattice_spacing` (dimples at most ``fraction`` r) covering a square of side
    ``2 extent`` about the projection of ``centre`` (not yet clipped to the grain)."""
    s = float(lattice_spacing(r, fraction))
    u, v = _basis(plane.normal)
    k = np.arange(-np.ceil(extent / s), np.ceil(extent / s) + 1) * s
    a, b = np.meshgrid(k, k, indexing="ij")
    foot = centre + (plane.offset - centre @ plane.normal) * plane.normal
    return foot + a.reshape(-1, 1) * u + b.reshape(-1, 1) * v - r * plane.normal


def edge_row(p1: Plane, p2: Plane, r: float, fraction: float, extent: float, centre: np.ndarray) -> np.ndarray:
    """Centres ``(m, 3)`` of spheres of radius r tangent to both planes from inside, in a row along
    their line of intersection at :func:`lattice_spacing` (``edge``), over ``2 extent`` about the
    point of the line nearest ``centre``; empty for (nearly) parallel planes."""
    t = np.cross(p1.normal, p2.normal)
    if np.linalg.norm(t) < np.sin(np.radians(20)):
        return np.empty((0, 3))
    t /= np.linalg.norm(t)
    a = np.stack([p1.normal, p2.normal, t])
    c0 = np.linalg.solve(a, [p1.offset - r, p2.offset - r, centre @ t])
    s = float(lattice_spacing(r, fraction, edge=True))
    k = np.arange(-np.ceil(extent / s), np.ceil(extent / s) + 1) * s
    return c0 + k[:, None] * t


def tangent_candidates(planes: list[Plane], rho: np.ndarray, h: float, origin: np.ndarray, radii, fraction: float):
    """Face-lattice and edge-row balls of each radius in ``radii`` (:func:`face_lattice`,
    :func:`edge_row`) that lie inside the grain: centres ``(m, 3)`` and radii ``(m,)``."""
    origin = np.asarray(origin, float)
    span = np.array(rho.shape) * h
    centre, extent = origin + span / 2, float(np.linalg.norm(span)) / 2
    cs, rs = [], []
    for r in radii:
        sets = [face_lattice(p, r, fraction, extent, centre) for p in planes]
        sets += [edge_row(p, q, r, fraction, extent, centre) for i, p in enumerate(planes) for q in planes[i + 1:]]
        c = np.vstack(sets)
        c = c[_inside_ball(c, r, rho, h, origin)]
        cs.append(c)
        rs.append(np.full(len(c), float(r)))
    return np.vstack(cs), np.concatenate(rs)
