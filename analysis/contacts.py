"""Contact sets of a snapshot: per member or merged per particle pair, coordination, rattlers,
strong network, mobilisation, force chains (numpy only; no YADE).

A contact set is a dict of arrays: ``pairs`` (C, 2) particle ids, ``normal`` (C, 3) unit, from
particle 1 to particle 2, ``fn`` (C,) normal force (compression positive, N), ``ft`` (C, 3)
tangential force on particle 2 (N), ``branch`` (C, 3) from particle 1's centroid to particle 2's
(m). The force particle 1 exerts on particle 2 is ``fn n + ft``.

Two clumps may touch through several member spheres. :func:`per_member` keeps every sphere
contact; :func:`merged` makes one contact per particle pair: the summed force, the force-weighted
mean normal (normalised), ``fn`` and ``ft`` the summed force's parts along and across it, and the
pair's branch. Where no pair touches twice the two sets are the same.

Conventions: SI units, compression positive; axes as in the scene (2D: the x-y plane).
"""
from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components


def per_member(d: dict) -> dict:
    """Every sphere-sphere contact of a snapshot (``analysis.snapshot.load``) as a contact set.

    Parameters
    ----------
    d : dict
        A snapshot (:func:`analysis.snapshot.load`).

    Returns
    -------
    dict
        Contact set (module docstring): ``pairs`` (C, 2), ``normal`` (C, 3), ``fn`` (C,) N,
        ``ft`` (C, 3) N, ``branch`` (C, 3) m.
    """
    return {"pairs": d["contact_particles"].astype(int), "normal": d["contact_normal"], "fn": d["contact_fn"],
            "ft": d["contact_fs"], "branch": d["contact_branch"]}


def merged(cs: dict) -> dict:
    """One contact per particle pair (forces summed), see the module docstring.

    Parameters
    ----------
    cs : dict
        Contact set, one contact per touching sphere pair (:func:`per_member`).

    Returns
    -------
    dict
        Contact set with one contact per particle pair (K <= C rows, pairs sorted, oriented from the
        smaller id to the larger) and ``multiplicity`` (K,), the sphere contacts merged in each.
    """
    pairs = np.sort(cs["pairs"], axis=1)
    flip = pairs[:, 0] != cs["pairs"][:, 0]  # orient every contact from the smaller id to the larger
    sign = np.where(flip, -1.0, 1.0)[:, None]
    force = sign * (cs["fn"][:, None] * cs["normal"] + cs["ft"])  # on the larger id
    normal, branch = sign * cs["normal"], sign * cs["branch"]
    keys, inv = _unique_rows(pairs)
    n_pairs = len(keys)
    f_sum = np.zeros((n_pairs, 3))
    n_sum = np.zeros((n_pairs, 3))
    b = np.zeros((n_pairs, 3))
    np.add.at(f_sum, inv, force)
    np.add.at(n_sum, inv, np.maximum(cs["fn"], 0)[:, None] * normal + 1e-300 * normal)
    b[inv] = branch
    n_hat = n_sum / np.linalg.norm(n_sum, axis=1, keepdims=True)
    fn = np.einsum("ci,ci->c", f_sum, n_hat)
    return {"pairs": keys, "normal": n_hat, "fn": fn, "ft": f_sum - fn[:, None] * n_hat, "branch": b,
            "multiplicity": np.bincount(inv, minlength=n_pairs)}


def _unique_rows(pairs: np.ndarray):
    """Unique rows of an integer (C, 2) array (sorted) and the inverse, through one int64 key."""
    pairs = np.asarray(pairs, np.int64).reshape(-1, 2)
    base = int(pairs.max()) + 1 if len(pairs) else 1
    keys, inv = np.unique(pairs[:, 0] * base + pairs[:, 1], return_inverse=True)
    return np.column_stack([keys // base, keys % base]), inv.ravel()


def _index(particle_ids: np.ndarray, ids: np.ndarray) -> np.ndarray:
    """Positions of ``ids`` in the sorted array ``particle_ids`` (an id not in it is an error)."""
    k = np.searchsorted(particle_ids, ids)
    if np.any(k >= len(particle_ids)) or np.any(particle_ids[np.minimum(k, len(particle_ids) - 1)] != ids):
        raise ValueError("a contact names a particle that is not in particle_ids")
    return k


def _pair_index(cs: dict, particle_ids: np.ndarray, load_bearing: bool = False) -> np.ndarray:
    """Distinct touching pairs as positions in ``particle_ids``, (K, 2)."""
    pairs = cs["pairs"][cs["fn"] > 0] if load_bearing else cs["pairs"]
    pairs = _unique_rows(np.sort(pairs, axis=1))[0]
    return _index(particle_ids, pairs.ravel()).reshape(-1, 2)


def contacts_per_particle(cs: dict, particle_ids: np.ndarray) -> np.ndarray:
    """Number of distinct touching partners of each particle, (P,) in the order of the sorted
    ``particle_ids``.

    Parameters
    ----------
    cs : dict
        Contact set.
    particle_ids : (P,) int array
        Sorted particle ids.

    Returns
    -------
    (P,) int array
        Contacts of each particle (a pair touching twice counts twice unless ``cs`` is merged).
    """
    return np.bincount(_pair_index(cs, particle_ids).ravel(), minlength=len(particle_ids))


def rattlers(cs: dict, particle_ids: np.ndarray, dim: int, frictional: bool = False) -> np.ndarray:
    """Boolean (P,): particles with too few load-bearing partners to be in equilibrium, removed
    iteratively (removing one can make its neighbours rattlers): the complement of the k-core of the
    contact graph, peeled front by front. k = dim + 1 without friction (the normal forces alone must
    balance); k = 2 with friction, where two contacts whose forces lie inside their friction cones
    can hold a particle (one contact never can). The frictionless rule on a frictional 2D packing at
    z of about 3 peels it whole: every particle of a 150-disc run at mu = 0.5 came out a rattler.

    Parameters
    ----------
    cs : dict
        Contact set (only contacts with ``fn > 0`` bear load).
    particle_ids : (P,) int array
        Sorted particle ids.
    dim : int
        2 or 3.
    frictional : bool
        Whether the contacts have friction (mu > 0).

    Returns
    -------
    (P,) bool array
        True for a rattler.
    """
    a = _pair_index(cs, particle_ids, load_bearing=True)
    n = len(particle_ids)
    adj = coo_matrix((np.ones(2 * len(a)), (np.r_[a[:, 0], a[:, 1]], np.r_[a[:, 1], a[:, 0]])), shape=(n, n)).tocsr()
    indptr, indices = adj.indptr, adj.indices
    count = np.diff(indptr)
    k = 2 if frictional else dim + 1
    out = np.zeros(n, bool)
    new = np.flatnonzero(count < k)
    while new.size:
        out[new] = True
        starts, lens = indptr[new], indptr[new + 1] - indptr[new]
        nb = indices[np.repeat(starts - np.cumsum(np.r_[0, lens[:-1]]), lens) + np.arange(lens.sum())]
        np.subtract.at(count, nb, 1)
        cand = np.unique(nb)
        new = cand[(count[cand] < k) & ~out[cand]]
    return out


def coordination(cs: dict, particle_ids: np.ndarray, dim: int, frictional: bool = False) -> dict:
    """Coordination numbers: ``z`` = 2 C / P (distinct pairs), ``z_no_rattlers`` (rattlers and their
    contacts removed), ``z_mechanical`` = (2 C - P1) / (P - P0 - P1) (Thornton 2000; P0, P1 particles
    with 0 or 1 partner), ``rattler_fraction``.

    Parameters
    ----------
    cs : dict
        Contact set (merged: one contact per pair).
    particle_ids : (P,) int array
        Sorted particle ids.
    dim : int
        2 or 3.
    frictional : bool
        Whether the contacts have friction (the rattler rule of :func:`rattlers`).

    Returns
    -------
    dict
        ``z``, ``z_no_rattlers``, ``z_mechanical`` (contacts per particle) and ``rattler_fraction``.
    """
    a = _pair_index(cs, particle_ids)
    n_per = np.bincount(a.ravel(), minlength=len(particle_ids))
    c, p = len(a), len(particle_ids)
    r = rattlers(cs, particle_ids, dim, frictional)
    keep = ~r[a[:, 0]] & ~r[a[:, 1]]
    p0, p1 = int(np.sum(n_per == 0)), int(np.sum(n_per == 1))
    return {"z": 2 * c / p, "z_no_rattlers": 2 * keep.sum() / max(1, p - r.sum()),
            "z_mechanical": (2 * c - p1) / max(1, p - p0 - p1), "rattler_fraction": float(r.mean())}


def strong(cs: dict) -> np.ndarray:
    """Boolean (C,): the strong network, f_n > <f_n> (Radjai et al. 1998).

    Parameters
    ----------
    cs : dict
        Contact set.

    Returns
    -------
    (C,) bool array
        True where ``fn`` exceeds the mean normal force.
    """
    return cs["fn"] > cs["fn"].mean()


def mobilisation(cs: dict, mu: float) -> np.ndarray:
    """Mobilisation index |f_t| / (mu f_n), (C,); 1 at sliding, NaN where f_n <= 0.

    Parameters
    ----------
    cs : dict
        Contact set.
    mu : float
        Contact friction coefficient (tan of the friction angle).

    Returns
    -------
    (C,) array
        ``|ft| / (mu fn)`` (dimensionless).
    """
    fn = np.where(cs["fn"] > 0, cs["fn"], np.nan)
    return np.linalg.norm(cs["ft"], axis=1) / (mu * fn)


def sliding_fraction(cs: dict, mu: float, tol: float = 1e-3) -> float:
    """Share of contacts at the Coulomb limit (mobilisation >= 1 - tol).

    Parameters
    ----------
    cs : dict
        Contact set.
    mu : float
        Contact friction coefficient.
    tol : float
        Tolerance below 1 that still counts as sliding.

    Returns
    -------
    float
        Share of the contacts, in [0, 1].
    """
    m = mobilisation(cs, mu)
    return float(np.mean(np.nan_to_num(m) >= 1 - tol))


def force_chains(cs: dict, max_angle_deg: float = 45.0, min_particles: int = 3) -> dict:
    """Force chains: particles joined by strong contacts that continue in a straight line.

    Two strong contacts of one particle belong to the same chain when their branch vectors leaving
    that particle are within ``max_angle_deg`` of being opposite. Chains are the connected groups
    of strong contacts so linked, kept when they join at least ``min_particles`` particles.
    Returns ``n_chains``, ``mean_particles``, ``max_particles`` and ``particle_fraction`` (of the
    particles of the strong network that are in a chain), and ``chains`` (list of particle-id arrays).

    Parameters
    ----------
    cs : dict
        Contact set (merged).
    max_angle_deg : float
        Largest deviation from collinear of two strong contacts of one particle (degrees).
    min_particles : int
        Fewest particles of a chain that counts.

    Returns
    -------
    dict
        ``n_chains``; ``mean_particles`` and ``max_particles`` (particles per chain);
    ``particle_fraction`` (share of the particles with a strong contact that are in a chain);
    ``chains`` (list of arrays of particle ids).
    """
    s = np.flatnonzero(strong(cs))
    pairs, br = cs["pairs"][s], cs["branch"][s]
    ends = np.concatenate([pairs[:, 0], pairs[:, 1]])  # particle at each end of each strong contact
    out_dir = np.concatenate([br, -br])  # branch leaving that particle
    out_dir = out_dir / np.linalg.norm(out_dir, axis=1, keepdims=True)
    edge = np.concatenate([np.arange(len(s)), np.arange(len(s))])
    order = np.argsort(ends, kind="stable")
    ends, out_dir, edge = ends[order], out_dir[order], edge[order]
    cos_max = -np.cos(np.radians(max_angle_deg))
    rows, cols = [], []
    for offset in range(1, len(ends)):  # every two strong contacts of one particle (groups are small)
        same = np.flatnonzero(ends[offset:] == ends[:-offset])
        if not same.size:
            break
        straight = np.einsum("ci,ci->c", out_dir[same], out_dir[same + offset]) <= cos_max
        rows.append(edge[same[straight]])
        cols.append(edge[same[straight] + offset])
    rows = np.concatenate(rows) if rows else np.zeros(0, int)
    cols = np.concatenate(cols) if cols else np.zeros(0, int)
    g = coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(len(s), len(s)))
    _, label = connected_components(g, directed=False)
    # particles of each chain: unique (label, particle) couples
    lab_part = _unique_rows(np.column_stack([np.repeat(label, 2), pairs.ravel()]))[0]
    sizes = np.bincount(lab_part[:, 0], minlength=label.max() + 1 if len(label) else 0)
    keep = np.flatnonzero(sizes >= min_particles)
    in_chain = np.isin(lab_part[:, 0], keep)
    chains = np.split(lab_part[in_chain, 1], np.flatnonzero(np.diff(lab_part[in_chain, 0])) + 1) if in_chain.any() else []
    n_strong_particles = len(np.unique(pairs))
    n_in = len(np.unique(lab_part[in_chain, 1]))
    return {"n_chains": len(keep), "mean_particles": float(sizes[keep].mean()) if keep.size else 0.0,
            "max_particles": int(sizes[keep].max()) if keep.size else 0,
            "particle_fraction": n_in / n_strong_particles if n_strong_particles else 0.0, "chains": chains}
