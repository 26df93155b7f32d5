"""Strain localisation from particle displacements between two snapshots (no YADE).

Each particle's displacement gradient G is the least-squares fit of its neighbours' relative
displacements against their relative positions (neighbours: centroids within ``radius`` in the
first snapshot): du_j - du_i ~ G (x_j - x_i). From G: the deviatoric strain accumulated between
the two snapshots (2D: the largest shear strain sqrt(((e_xx - e_yy)/2)^2 + e_xy^2); 3D:
sqrt(2/3 e':e')) and the rotation of the material; particle rotations come from the orientation
quaternions. A band is looked for on the strain accumulated since the peak (the caller passes the
peak snapshot and a later one), never on one increment.

Band detection (:func:`detect_band`). Particles nearer than ``radius`` to the convex hull of the
centroids are left out (:func:`interior`). For every candidate orientation (2D: the band's
direction every 2 degrees; 3D: normals spread evenly over a hemisphere), positions are projected
on the normal and binned (bins of ``radius``); the share of the strain's variance the binned
profile explains, eta^2, is the scan statistic. Its largest value over the orientations is
compared with its distribution when the field has no band: the same maximum after the field is
cut into square (3D: cubic) blocks of side 3 ``radius`` (longer than the 2 ``radius`` over which
two gradients share neighbours, so that their noise is correlated) and the blocks are moved to
each other's places at random. The strain of every particle is then fitted, orientation
included, with a plateau and a band of uniform strain smoothed as the gradient fit smooths it
(:func:`band_profile`, :func:`kernel_sd`), the two adding in quadrature. A band is reported when
the field beats the permuted fields (p <= ``alpha``), the band's own strain (the height) is at
least ``min_contrast`` times the plateau, and the band is at least as thick as the smoothing and
thinner than half the sample across it. Uncertainties: a bootstrap over the same blocks
(resampled with replacement, the fit repeated), 95 % percentile intervals.

Angles (:func:`detect_band`): ``inclination_deg`` is the angle, in [0, 90] degrees, between the
band and the plane normal to the axial (major principal stress) axis: in the biaxial test (axial
axis y) the angle from the horizontal x axis, the minor principal stress direction, which is how
the Mohr-Coulomb 45 + phi/2 and Roscoe 45 + psi/2 orientations are stated
(:func:`mohr_coulomb_deg`, :func:`roscoe_deg`); in 3D the band plane's dip. In 2D
``direction_deg`` also says which of the two mirror bands it is: the band's direction
counter-clockwise from +x, in [0, 180).
"""
from __future__ import annotations

import math

import numpy as np
from scipy import optimize, special
from scipy.spatial import ConvexHull, QhullError, cKDTree

from . import intervals


def displacement_gradient(x0: np.ndarray, x1: np.ndarray, radius: float, dim: int) -> np.ndarray:
    """Per-particle displacement gradient, (P, dim, dim); NaN where fewer than dim + 1 neighbours.

    Parameters
    ----------
    x0, x1 : (P, 3) arrays
        Particle centroids at the two snapshots (m), same order.
    radius : float
        Neighbourhood radius in the first snapshot (m).
    dim : int
        2 (x-y plane) or 3.

    Returns
    -------
    (P, dim, dim) array
        Displacement gradient (dimensionless).
    """
    x0, u = x0[:, :dim], (x1 - x0)[:, :dim]
    pairs = cKDTree(x0).query_pairs(radius, output_type="ndarray")
    dx = x0[pairs[:, 1]] - x0[pairs[:, 0]]
    du = u[pairs[:, 1]] - u[pairs[:, 0]]
    a = np.zeros((len(x0), dim, dim))
    b = np.zeros((len(x0), dim, dim))
    for side in (0, 1):  # each pair counts for both particles (the sign cancels in both sums)
        np.add.at(a, pairs[:, side], np.einsum("ci,cj->cij", dx, dx))
        np.add.at(b, pairs[:, side], np.einsum("ci,cj->cij", du, dx))
    count = np.bincount(pairs.ravel(), minlength=len(x0))
    g = np.full((len(x0), dim, dim), np.nan)
    ok = (count >= dim + 1) & (np.abs(np.linalg.det(a)) > 0)
    g[ok] = b[ok] @ np.linalg.inv(a[ok])
    return g


def deviatoric_strain(g: np.ndarray) -> np.ndarray:
    """Deviatoric strain of each gradient, (P,) (module docstring).

    Parameters
    ----------
    g : (P, dim, dim) array
        Displacement gradients (:func:`displacement_gradient`).

    Returns
    -------
    (P,) array
        Deviatoric strain between the two snapshots (dimensionless; NaN where ``g`` is).
    """
    e = 0.5 * (g + np.swapaxes(g, 1, 2))
    if g.shape[1] == 2:
        return np.sqrt(((e[:, 0, 0] - e[:, 1, 1]) / 2) ** 2 + e[:, 0, 1] ** 2)
    dev = e - np.trace(e, axis1=1, axis2=2)[:, None, None] / 3 * np.eye(3)
    return np.sqrt(2 / 3 * np.sum(dev * dev, axis=(1, 2)))


def rotation_increment(q0: np.ndarray, q1: np.ndarray, dim: int) -> np.ndarray:
    """Rotation of each particle between two orientations (w, x, y, z) (rad); in 2D signed about z.

    Parameters
    ----------
    q0, q1 : (P, 4) arrays
        Unit quaternions (w, x, y, z) at the two snapshots, same order.
    dim : int
        2 (rotation about z, signed, in (-pi, pi]) or 3 (angle of the relative rotation, in [0, pi]).

    Returns
    -------
    (P,) array
        Rotation (rad).
    """
    if dim == 2:
        a0, a1 = (2 * np.arctan2(q[:, 3], q[:, 0]) for q in (q0, q1))
        return np.angle(np.exp(1j * (a1 - a0)))
    w = np.abs(np.einsum("ci,ci->c", q0, q1))  # |<q0, q1>| = cos(angle / 2)
    return 2 * np.arccos(np.clip(w, -1, 1))


def kernel_sd(radius: float, dim: int) -> float:
    """Standard deviation (m) of the smoothing the gradient fit applies across a band.

    For a displacement that varies along one direction s only, the least-squares gradient over
    the neighbours within ``radius`` is a weighted mean of the true gradient: a pair at offset d
    along s weighs d^2 and averages the gradient uniformly over its length. With neighbours
    spread uniformly in a disc (2D) or a ball (3D) the kernel's variance is r^2 / 6 or r^2 / 7.

    Parameters
    ----------
    radius : float
        Neighbourhood radius of :func:`displacement_gradient` (m).
    dim : int
        2 or 3.

    Returns
    -------
    float
        r / sqrt(6) (2D) or r / sqrt(7) (3D), in m.
    """
    return radius / math.sqrt(6.0 if dim == 2 else 7.0)


def band_profile(s: np.ndarray, offset: float, thickness: float, smoothing: float) -> np.ndarray:
    """A band of uniform strain and unit height, ``thickness`` wide, smoothed by a Gaussian.

    Parameters
    ----------
    s : (P,) array
        Signed distance along the band normal (m).
    offset : float
        Position of the band's mid-plane along the normal (m).
    thickness : float
        Width of the band of uniform strain (m).
    smoothing : float
        Standard deviation of the smoothing (m, > 0; :func:`kernel_sd`).

    Returns
    -------
    (P,) array
        0.5 [erf((u + w/2) / (sqrt 2 tau)) - erf((u - w/2) / (sqrt 2 tau))], u = s - offset:
        1 deep inside the band, 0 far from it.
    """
    u = (np.asarray(s, float) - offset) / (math.sqrt(2.0) * smoothing)
    h = 0.5 * thickness / (math.sqrt(2.0) * smoothing)
    return 0.5 * (special.erf(u + h) - special.erf(u - h))


def mohr_coulomb_deg(phi_deg):
    """Mohr-Coulomb orientation of a shear band: 45 + phi / 2 degrees from the minor principal
    stress direction (from the horizontal in the biaxial test).

    Parameters
    ----------
    phi_deg : float or array
        Friction angle (degrees), e.g. the peak angle of :func:`analysis.strength.summarise`.

    Returns
    -------
    float or array
        Inclination (degrees).
    """
    return 45.0 + 0.5 * np.asarray(phi_deg, float) if np.ndim(phi_deg) else 45.0 + 0.5 * float(phi_deg)


def roscoe_deg(psi_deg):
    """Roscoe orientation of a shear band: 45 + psi / 2 degrees from the minor principal stress
    direction, psi the dilatancy angle (:func:`analysis.strength.dilatancy_deg`: in plane strain,
    sin psi = -d eps_v / (d eps_1 - d eps_3) with strains compression positive, so dilation
    positive).

    Parameters
    ----------
    psi_deg : float or array
        Dilatancy angle (degrees).

    Returns
    -------
    float or array
        Inclination (degrees).
    """
    return mohr_coulomb_deg(psi_deg)  # the same form, the angle it takes differs


def across_seeds(inclination_deg, thickness, mohr_coulomb, roscoe) -> dict:
    """The band of one cell over its seeds: each run's band one sample, with the seeds' t-interval.

    Parameters
    ----------
    inclination_deg, thickness, mohr_coulomb, roscoe : (n,) array_like
        Per run of the cell: its band's inclination (degrees; NaN where no band was found), its
        thickness (any length unit, NaN likewise) and its own Mohr-Coulomb and Roscoe orientations
        (degrees, from its peak friction and dilatancy angles).

    Returns
    -------
    dict
        ``runs`` (n), ``bands`` (those with a band: the rest are left out, so the intervals are of
        the runs that localised), ``inclination_deg`` and ``thickness``
        (:func:`analysis.intervals.mean_interval`), ``mohr_coulomb_deg`` and ``roscoe_deg`` (their
        means over the runs with a band) and ``minus_mohr_coulomb`` and ``minus_roscoe``
        (:func:`analysis.intervals.paired_difference` of inclination minus each orientation, run by
        run: the band is told apart from an orientation only where that interval excludes zero).
    """
    inc, th = np.asarray(inclination_deg, float), np.asarray(thickness, float)
    mc, ro = np.asarray(mohr_coulomb, float), np.asarray(roscoe, float)
    if not inc.shape == th.shape == mc.shape == ro.shape or inc.ndim != 1:
        raise ValueError(f"per-run arrays of different shapes: {inc.shape}, {th.shape}, {mc.shape}, {ro.shape}")
    band = np.isfinite(inc)
    return {"runs": int(inc.size), "bands": int(band.sum()),
            "inclination_deg": intervals.mean_interval(inc[band]), "thickness": intervals.mean_interval(th[band]),
            "mohr_coulomb_deg": float(np.mean(mc[band])) if band.any() else math.nan,
            "roscoe_deg": float(np.mean(ro[band])) if band.any() else math.nan,
            "minus_mohr_coulomb": intervals.paired_difference(inc[band], mc[band]),
            "minus_roscoe": intervals.paired_difference(inc[band], ro[band])}


def _axes(dim: int, axial: int) -> tuple[int, ...]:
    return (axial,) + tuple(a for a in ((axial + 1) % 3, (axial + 2) % 3) if a < dim)


def _normal(angles: np.ndarray, dim: int, axial: int) -> np.ndarray:
    """Unit band normals of orientation parameters, (..., dim): 2D angles (theta,), the band's
    direction from +x; 3D (a, b), the normal's angle from the axial axis and its azimuth."""
    angles = np.asarray(angles, float)
    n = np.zeros(angles.shape[:-1] + (dim,))
    if dim == 2:
        n[..., 0], n[..., 1] = -np.sin(angles[..., 0]), np.cos(angles[..., 0])
        return n
    a, b = angles[..., 0], angles[..., 1]
    ax, p, q = _axes(3, axial)
    n[..., ax], n[..., p], n[..., q] = np.cos(a), np.sin(a) * np.cos(b), np.sin(a) * np.sin(b)
    return n


def _angles_of(normal: np.ndarray, dim: int, axial: int) -> np.ndarray:
    """Inverse of :func:`_normal` for one normal."""
    if dim == 2:
        return np.array([math.atan2(-normal[0], normal[1])])
    ax, p, q = _axes(3, axial)
    return np.array([math.acos(np.clip(normal[ax], -1, 1)), math.atan2(normal[q], normal[p])])


def _inclination(normal: np.ndarray, axial: int) -> np.ndarray:
    """Angle (degrees, [0, 90]) between band planes of normals (..., dim) and the plane normal to the axial axis."""
    return np.degrees(np.arccos(np.clip(np.abs(normal[..., axial]), 0, 1)))


def candidate_normals(dim: int, n: int | None = None) -> np.ndarray:
    """Band normals to scan, (D, dim): 2D every 2 degrees of the band's direction (n: their
    number, 90 by default); 3D n (default 600, about 6 degrees apart) nearly even directions on the upper hemisphere (a
    Fibonacci lattice), z >= 0."""
    if dim == 2:
        t = np.radians(np.arange(n or 90) * 180.0 / (n or 90))
        return np.column_stack([-np.sin(t), np.cos(t)])
    n = n or 600
    k = np.arange(n) + 0.5
    z = 1 - k / n  # uniform in z on (0, 1]: uniform in area on the hemisphere
    phi = math.pi * (3 - math.sqrt(5)) * k
    r = np.sqrt(1 - z * z)
    return np.column_stack([r * np.cos(phi), r * np.sin(phi), z])


def scan(x: np.ndarray, strain: np.ndarray, normals: np.ndarray, bin_width: float) -> np.ndarray:
    """Share of the strain's variance explained by its profile along each normal, (D,).

    Parameters
    ----------
    x : (P, dim) array
        Positions (m).
    strain : (P,) array
        Strain of each particle (finite).
    normals : (D, dim) array
        Unit normals.
    bin_width : float
        Width of the profile's bins along the normal (m).

    Returns
    -------
    (D,) array
        eta^2 = sum_k n_k (mean_k - mean)^2 / sum_i (strain_i - mean)^2, in [0, 1] (0 when the
        strain is constant).
    """
    s = (x - x.mean(axis=0)) @ normals.T
    k = np.floor((s - s.min(axis=0)) / bin_width).astype(np.int64)
    nb = int(k.max()) + 1
    flat = (k + nb * np.arange(normals.shape[0])).ravel()
    e = strain - strain.mean()
    counts = np.bincount(flat, minlength=nb * len(normals)).reshape(len(normals), nb)
    sums = np.bincount(flat, weights=np.broadcast_to(e[:, None], s.shape).ravel(),
                       minlength=nb * len(normals)).reshape(len(normals), nb)
    total = float(e @ e)
    with np.errstate(invalid="ignore", divide="ignore"):
        between = np.where(counts > 0, sums * sums / np.maximum(counts, 1), 0.0).sum(axis=1)
    return between / total if total > 0 else np.zeros(len(normals))


def interior(x: np.ndarray, radius: float) -> np.ndarray:
    """Particles whose whole neighbourhood lies inside the sample: at least ``radius`` inside the
    convex hull of the centroids (a boundary particle's gradient is fitted on a one-sided
    neighbourhood and its strain is biased).

    Parameters
    ----------
    x : (P, dim) array
        Centroids (m).
    radius : float
        Neighbourhood radius (m).

    Returns
    -------
    (P,) bool array
    """
    try:
        hull = ConvexHull(x)
    except (QhullError, ValueError):
        return np.zeros(len(x), bool)
    depth = -(x @ hull.equations[:, :-1].T + hull.equations[:, -1]).max(axis=1)  # distance inside
    return depth >= radius


def _blocks(x: np.ndarray, block: float) -> tuple[np.ndarray, np.ndarray]:
    """Block of each particle (index into the occupied blocks) and the blocks' lower corners."""
    cell = np.floor((x - x.min(axis=0)) / block).astype(np.int64)
    keys, which = np.unique(cell, axis=0, return_inverse=True)
    return which.ravel(), keys * block + x.min(axis=0)


def _dnormal(angles: np.ndarray, dim: int, axial: int) -> np.ndarray:
    """Derivatives of :func:`_normal` with respect to its parameters, (n_angles, dim)."""
    if dim == 2:
        t = angles[0]
        return np.array([[-math.cos(t), -math.sin(t)]])
    a, b = angles
    ax, p, q = _axes(3, axial)
    d = np.zeros((2, 3))
    d[0, ax], d[0, p], d[0, q] = -math.sin(a), math.cos(a) * math.cos(b), math.cos(a) * math.sin(b)
    d[1, p], d[1, q] = -math.sin(a) * math.sin(b), math.sin(a) * math.cos(b)
    return d


def _fit(x, strain, start, smoothing, dim, axial, extent):
    """Least-squares fit of the band model to every particle's strain,
    strain = sqrt(plateau^2 + (height * band_profile)^2) (the band's shear and the background's
    strain, of unrelated directions, add in quadrature). Parameters, in order: the orientation
    (:func:`_normal`), the offset of the mid-plane from the particles' centroid along the normal
    (m), the thickness (m), the height and the plateau (strain). Returns the fitted parameters and
    the unit normal."""
    na = 1 if dim == 2 else 2
    xc = x - x.mean(axis=0)
    k = 1.0 / (math.sqrt(2 * math.pi) * smoothing)

    def parts(p):
        s = xc @ _normal(p[:na], dim, axial)
        off, w, height, plateau = p[na:]
        h = band_profile(s, off, w, smoothing)
        e = np.sqrt(plateau ** 2 + (height * h) ** 2) + 1e-300
        return s, h, e

    def residual(p):
        return parts(p)[2] - strain

    def jacobian(p):
        s, h, e = parts(p)
        off, w, height, plateau = p[na:]
        u = s - off
        gp = k * np.exp(-0.5 * ((u + w / 2) / smoothing) ** 2)
        gm = k * np.exp(-0.5 * ((u - w / 2) / smoothing) ** 2)
        dh_du, dh_dw = gp - gm, 0.5 * (gp + gm)
        f = height ** 2 * h / e  # d e / d h
        j = np.empty((len(s), na + 4))
        j[:, :na] = (f * dh_du)[:, None] * (xc @ _dnormal(p[:na], dim, axial).T)
        j[:, na], j[:, na + 1] = -f * dh_du, f * dh_dw
        j[:, na + 2], j[:, na + 3] = height * h * h / e, plateau / e
        return j

    lo = np.array([-np.inf] * na + [-np.inf, 0.0, 0.0, 0.0])
    hi = np.array([np.inf] * na + [np.inf, 2 * extent, np.inf, np.inf])
    p0 = np.clip(np.asarray(start, float), lo + 1e-9 * smoothing, hi - 1e-9 * smoothing)
    p = optimize.least_squares(residual, p0, jac=jacobian, bounds=(lo, hi), x_scale="jac").x
    return p, _normal(p[:na], dim, axial)


def detect_band(x: np.ndarray, strain: np.ndarray, dim: int, radius: float, axial: int | None = None,
                alpha: float = 0.01, min_contrast: float = 1.0, n_perm: int = 199, n_boot: int = 200,
                block: float | None = None, bin_width: float | None = None, n_directions: int | None = None,
                seed: int = 0) -> dict:
    """Whether a field of accumulated strain holds a shear band; if so its inclination and thickness
    with 95 % intervals (module docstring).

    Parameters
    ----------
    x : (P, 3) or (P, dim) array
        Particle centroids at the first snapshot (m).
    strain : (P,) array
        Deviatoric strain accumulated between the two snapshots (:func:`deviatoric_strain`,
        dimensionless); NaN are left out.
    dim : int
        2 (x-y plane) or 3.
    radius : float
        Neighbourhood radius the strain was computed with (m): it sets the smoothing
        (:func:`kernel_sd`), the bins (``radius`` wide) and the blocks (3 ``radius``).
    axial : int, optional
        Axis of the major principal stress, from whose normal plane the inclination is measured:
        1 (y, the biaxial test's; the default in 2D) or 2 (z, direct shear's vertical; the
        default in 3D).
    alpha : float
        Significance level of the permutation test.
    min_contrast : float
        Smallest ratio of the band's own strain (the fitted height) to the plateau.
    n_perm, n_boot : int
        Block permutations for the test (at least 1 / ``alpha`` - 1) and bootstrap resamples for
        the intervals (0: none).
    block, bin_width : float, optional
        Block side and bin width (m), defaults 3 ``radius`` and ``radius``.
    n_directions : int, optional
        Orientations scanned (:func:`candidate_normals`).
    seed : int
        Seed of the permutations and the bootstrap.

    Returns
    -------
    dict
        ``band`` (bool) and ``reason`` (why not, or ``"band"``); ``statistic`` (the largest eta^2),
        ``p_value``, ``null_quantile`` (the permuted fields' statistic at 1 - ``alpha``); ``contrast`` (height / plateau); ``inclination_deg`` (degrees, [0, 90]: from
        the plane normal to the axial axis) with ``inclination_ci`` ([low, high]) and
        ``inclination_sd``; 2D ``direction_deg`` ([0, 180), from +x counter-clockwise) with
        ``direction_ci``; ``thickness`` (m) with ``thickness_ci`` and ``thickness_sd``;
        ``normal`` ((dim,) unit), ``centre`` ((dim,) m, the point of the mid-plane nearest the
        particles' centroid); ``plateau`` and ``height`` (strain); ``band_fraction`` (share of
        the particles within the band); ``n_particles``. Orientation, thickness and their
        intervals are NaN when there is no band; the fitted values stay under ``fit``.
    """
    axial = (1 if dim == 2 else 2) if axial is None else int(axial)
    if 1 / (n_perm + 1) > alpha:
        raise ValueError(f"n_perm={n_perm}: the smallest p-value, 1 / (n_perm + 1), must not exceed alpha={alpha}")
    x, e = np.asarray(x, float)[:, :dim], np.asarray(strain, float)
    n_all = len(e)
    ok = np.isfinite(e) & interior(x, radius)
    x, e = x[ok], e[ok]
    nan = math.nan
    out = {"band": False, "reason": "", "statistic": nan, "p_value": nan, "contrast": nan,
           "inclination_deg": nan, "inclination_ci": [nan, nan], "inclination_sd": nan,
           "thickness": nan, "thickness_ci": [nan, nan], "thickness_sd": nan,
           "normal": [nan] * dim, "centre": [nan] * dim, "plateau": nan, "height": nan,
           "band_fraction": nan, "n_particles": int(len(e)), "fit": {}}
    if dim == 2:
        out.update(direction_deg=nan, direction_ci=[nan, nan])
    if len(e) < 10 * (dim + 1) or np.ptp(e) <= 0:
        out["reason"] = (f"{len(e)} of {n_all} particles are a radius ({radius:.3g} m) inside the sample and have "
                         f"a strain: too few (at least {10 * (dim + 1)}), or their strains are all equal")
        return out
    block = 3 * radius if block is None else block
    bin_width = radius if bin_width is None else bin_width
    smoothing = kernel_sd(radius, dim)
    rng = np.random.default_rng(seed)
    normals = candidate_normals(dim, n_directions)
    eta = scan(x, e, normals, bin_width)
    best = int(np.argmax(eta))
    stat = float(eta[best])
    which, corners = _blocks(x, block)
    local = x - corners[which]
    null = np.empty(n_perm)
    for k in range(n_perm):
        moved = local + corners[rng.permutation(len(corners))][which]
        null[k] = scan(moved, e, normals, bin_width).max()
    p_value = float((1 + np.sum(null >= stat)) / (1 + n_perm))
    # the fit, from the best orientation's binned profile
    n0 = normals[best]
    c = x.mean(axis=0)
    s = (x - c) @ n0
    extent = float(np.ptp(s))
    kb = np.floor((s - s.min()) / bin_width).astype(int)
    cnt = np.bincount(kb)
    prof = np.bincount(kb, weights=e) / np.maximum(cnt, 1)
    sparse = cnt < max(3, 0.2 * np.median(cnt[cnt > 0]))
    if not sparse.all():
        prof[sparse] = np.nan
    plateau0 = float(np.median(e))
    top = int(np.nanargmax(prof))
    height0 = max(float(prof[top]) - plateau0, 1e-12)
    above = np.nan_to_num(prof, nan=-np.inf) > plateau0 + 0.5 * height0
    lo_k, hi_k = top, top
    while lo_k > 0 and above[lo_k - 1]:
        lo_k -= 1
    while hi_k < len(prof) - 1 and above[hi_k + 1]:
        hi_k += 1
    w0 = (hi_k - lo_k + 1) * bin_width
    start = np.r_[_angles_of(n0, dim, axial), s.min() + (lo_k + hi_k + 1) / 2 * bin_width, min(w0, extent),
                  height0, plateau0]
    na = 1 if dim == 2 else 2
    p, n = _fit(x, e, start, smoothing, dim, axial, extent)
    offset, w, height, plateau = p[na:na + 4]
    incl = float(_inclination(n, axial))
    contrast = float(height / plateau) if plateau > 0 else math.inf
    s = (x - c) @ n
    across = float(np.ptp(s))
    fit = {"inclination_deg": incl, "thickness": float(w), "contrast": contrast, "normal": n.tolist(),
           "offset": float(offset)}
    if dim == 2:
        fit["direction_deg"] = float(math.degrees(p[0]) % 180.0)
    out.update(statistic=stat, p_value=p_value, contrast=contrast, plateau=float(plateau), height=float(height),
               fit=fit, null_quantile=float(np.quantile(null, 1 - alpha)) if n_perm else nan)
    if p_value > alpha:
        out["reason"] = f"no band: the profile is not above the permuted fields' (p = {p_value:.3g} > {alpha:g})"
    elif contrast < min_contrast:
        out["reason"] = f"no band: contrast {contrast:.3g} below {min_contrast:g}"
    elif w < smoothing:
        out["reason"] = f"no band: {w:.3g} m thick, thinner than the smoothing of the strain ({smoothing:.3g} m)"
    elif w >= 0.5 * across:
        out["reason"] = f"no band: {w:.3g} m thick, not under half the sample across it ({across:.3g} m)"
    else:
        out["reason"] = "band"
    if out["reason"] != "band":
        return out
    # bootstrap over blocks
    members = [np.flatnonzero(which == b) for b in range(len(corners))]
    incls, dirs, ws = [], [], []
    for _ in range(n_boot):
        pick = np.concatenate([members[b] for b in rng.integers(0, len(members), len(members))])
        pb, nb_ = _fit(x[pick], e[pick], p, smoothing, dim, axial, extent)
        incls.append(float(_inclination(nb_, axial)))
        ws.append(float(pb[na + 1]))
        if dim == 2:
            dirs.append(math.degrees(pb[0]) % 180.0)
    ci = lambda v: [float(q) for q in np.percentile(v, [2.5, 97.5])] if len(v) else [nan, nan]  # noqa: E731
    out.update(band=True, inclination_deg=incl, thickness=float(w), normal=n.tolist(),
               centre=(c + offset * n).tolist(), band_fraction=float(np.mean(np.abs(s - offset) < w / 2)),
               inclination_ci=ci(incls), inclination_sd=float(np.std(incls, ddof=1)) if len(incls) > 1 else nan,
               thickness_ci=ci(ws), thickness_sd=float(np.std(ws, ddof=1)) if len(ws) > 1 else nan)
    if dim == 2:
        d0 = fit["direction_deg"]
        wrapped = d0 + (np.asarray(dirs) - d0 + 90.0) % 180.0 - 90.0  # near d0, across the 0/180 seam
        out.update(direction_deg=d0, direction_ci=ci(wrapped))
    return out


def shear_band(x: np.ndarray, strain: np.ndarray, dim: int, bins: int = 30, radius: float | None = None) -> dict:
    """The band of :func:`detect_band` under the keys of the former detector (kept for its callers).

    Parameters
    ----------
    x : (P, 3) array
        Particle centroids (m).
    strain : (P,) array
        Deviatoric strain of each particle (NaN are left out).
    dim : int
        2 or 3.
    bins : int
        Unused (the bins are ``radius`` wide); kept for the callers.
    radius : float, optional
        Neighbourhood radius of the strain (m); default 3 x the median nearest-neighbour distance.

    Returns
    -------
    dict
        ``inclination_deg`` (2D: the band's direction from x, in [0, 180); 3D: the dip from the
        horizontal x-y plane), ``thickness`` (m) and ``band_fraction``, NaN when there is no band;
        ``band`` (bool). No intervals (no bootstrap).
    """
    if radius is None:
        xs = np.asarray(x, float)[:, :dim]
        d, _ = cKDTree(xs).query(xs, k=2)
        radius = 3 * float(np.median(d[:, 1]))
    b = detect_band(x, strain, dim, radius, n_perm=99, n_boot=0)
    incl = b["direction_deg"] if dim == 2 else b["inclination_deg"]
    return {"inclination_deg": incl, "thickness": b["thickness"],
            "band_fraction": b["band_fraction"], "band": b["band"]}


def band_between(d0: dict, d1: dict, dim: int, d50: float, axial: int, **detect) -> tuple[dict, dict]:
    """The band of the strain accumulated between two snapshots of the same particles.

    Parameters
    ----------
    d0, d1 : dict
        Snapshots (:mod:`analysis.snapshot`) in time order, e.g. the peak's and the last one.
    dim : int
        2 or 3.
    d50 : float
        Median particle diameter (m): neighbourhoods of 3 d50.
    axial : int
        The loading axis (1 in the biaxial test, 2 for direct shear's vertical).
    **detect
        Passed to :func:`detect_band`.

    Returns
    -------
    band : dict
        :func:`detect_band` of the accumulated deviatoric strain.
    field : dict
        ``x`` ((P, 3) centroids in ``d0``, m), ``strain`` and ``rotation`` ((P,), rad).

    Raises
    ------
    ValueError
        The two snapshots do not hold the same particles.
    """
    if not np.array_equal(d0["particle_id"], d1["particle_id"]):
        raise ValueError("the two snapshots do not hold the same particles")
    radius = 3 * d50
    g = displacement_gradient(d0["particle_pos"], d1["particle_pos"], radius, dim)
    field = {"x": d0["particle_pos"], "strain": deviatoric_strain(g),
             "rotation": rotation_increment(d0["particle_ori"], d1["particle_ori"], dim)}
    return detect_band(d0["particle_pos"], field["strain"], dim, radius, axial=axial, **detect), field
