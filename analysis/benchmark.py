"""Benchmark of the snapshot analysis: contacts per second for the full analysis of one snapshot
(:func:`analysis.analyze.snapshot_row`) against a plain Python loop over the contacts doing only
part of it (Love-Weber stress, fabric tensor, coordination count).

Run: ``scripts/benchmark-analysis [--contacts N] [--repeats R]``. The snapshot is synthetic and
seeded: a 2D packing-like cloud (particles on a jittered lattice, contacts between neighbours
closer than 1.1 spacing), exponential normal forces, tangential forces below the Coulomb limit.
Prints medians of R repeats, measured in one run.
"""
from __future__ import annotations

import argparse
import statistics
import sys
import time

import numpy as np
from scipy.spatial import cKDTree

from .analyze import snapshot_row


def synthetic_snapshot(n_contacts: int, seed: int = 0) -> dict:
    rng = np.random.default_rng(seed)
    side = int(np.ceil(np.sqrt(n_contacts / 1.8)))
    i, j = np.meshgrid(np.arange(side), np.arange(side), indexing="ij")
    pos = np.column_stack([i.ravel(), j.ravel(), np.zeros(side * side)]) * 1e-3
    pos[:, :2] += rng.normal(0, 5e-5, (len(pos), 2))
    pairs = cKDTree(pos[:, :2]).query_pairs(1.1e-3, output_type="ndarray")[:n_contacts]
    br = pos[pairs[:, 1]] - pos[pairs[:, 0]]
    n = br / np.linalg.norm(br, axis=1, keepdims=True)
    fn = rng.exponential(1.0, len(pairs))
    t = np.column_stack([-n[:, 1], n[:, 0], np.zeros(len(n))])
    fs = (rng.uniform(-0.5, 0.5, len(pairs)) * fn)[:, None] * t
    ids = np.arange(len(pos))
    return {"particle_id": ids, "particle_pos": pos, "particle_ori": np.tile([1.0, 0, 0, 0], (len(pos), 1)),
            "contact_particles": pairs, "contact_normal": n, "contact_fn": fn, "contact_fs": fs,
            "contact_branch": br, "volume": np.float64(side * side * 1e-6 * 1e-3)}


def plain_loop(d: dict) -> tuple:
    """Love-Weber stress, fabric tensor and contacts per particle with a Python loop per contact."""
    sigma = [[0.0] * 3 for _ in range(3)]
    fab = [[0.0] * 3 for _ in range(3)]
    count: dict[int, int] = {}
    for (a, b), n, fn, fs, br in zip(d["contact_particles"].tolist(), d["contact_normal"].tolist(),
                                     d["contact_fn"].tolist(), d["contact_fs"].tolist(), d["contact_branch"].tolist()):
        f = [fn * n[k] + fs[k] for k in range(3)]
        for r in range(3):
            for c in range(3):
                sigma[r][c] += f[r] * br[c]
                fab[r][c] += n[r] * n[c]
        count[a] = count.get(a, 0) + 1
        count[b] = count.get(b, 0) + 1
    return sigma, fab, count


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="scripts/benchmark-analysis", description=__doc__.splitlines()[0])
    ap.add_argument("--contacts", type=int, default=1_000_000)
    ap.add_argument("--repeats", type=int, default=3)
    a = ap.parse_args(argv)
    d = synthetic_snapshot(a.contacts)
    c = len(d["contact_fn"])
    full, loop = [], []
    for _ in range(a.repeats):
        t = time.perf_counter()
        snapshot_row(d, dim=2, mu=0.5)
        full.append(time.perf_counter() - t)
        t = time.perf_counter()
        plain_loop(d)
        loop.append(time.perf_counter() - t)
    tf, tl = statistics.median(full), statistics.median(loop)
    print(f"snapshot of {c} contacts, {len(d['particle_id'])} particles (median of {a.repeats})")
    print(f"full analysis (stress, anisotropies and fits, SFF, coordination, rattlers, strong network,"
          f" chains, PDF): {tf:.2f} s = {c / tf:.3g} contacts/s")
    print(f"plain Python loop (stress, fabric tensor, counts only): {tl:.2f} s = {c / tl:.3g} contacts/s")
    print(f"ratio (full vectorised analysis / partial plain loop, contacts/s): {tl / tf:.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
