"""A disc as a YADE sphere or as a one-sphere clump: the same particle, to rounding.

Run: ``yade -n -x -j1 yade_cases/sphere_or_clump_check.py OUT.json``. A 10 x 10 lattice of seed 2's
circular grain (1 mm, 0.1 % overlap, centres jittered by +-2 um) in a periodic 2D cell under a
velocity gradient, built three times by :func:`yade_cases.sample.insert`: as spheres, as one-sphere
clumps (``clump=True``), and as spheres with one centre moved by 1e-18 m (the size of a rounding
difference, as a reference for how far rounding alone carries the two apart). Each runs 1500 steps
from rest with the scenes' engines (:func:`yade_cases.scene.engines`, GlobalStiffnessTimeStepper
at safety 0.5, no damping); writes the bodies YADE integrates, the masses and inertias, the time
step, the stress (``getStress``) and every grain's position and spin.
"""
import sys

import numpy as np
from yade import O, utils
from yade.minieigenHP import Matrix3, Vector3

from shapes import records
from yade_cases import sample, scene

CIRCLE = "results/clumps/library_2d/seed2_circular.npz"
D, N, GAP, STEPS, RHO = 1e-3, 10, 0.999, 1500, 2650.0


def build(clump: bool, nudge: float = 0.0, n: int = N, grain: str = CIRCLE, safety: float | None = 0.5,
          dt_update: int = 10, gap: float = GAP) -> list[int]:
    """The lattice of n x n discs at rest in a fresh periodic scene, with the scenes' engines and
    the velocity gradient; ``clump``: as one-sphere clumps; ``nudge`` (m) moves the first grain
    along x; ``grain``: another 2D template of the library; ``gap``: the lattice's spacing (D);
    ``safety`` and ``dt_update``: the time stepper's (None: the fixed step 1e-7 s). Returns the
    grains' ids."""
    template = sample.load_templates(str(records.REPO / grain), 2)[0]
    rng = np.random.default_rng(1)
    O.reset()
    O.periodic = True
    O.cell.hSize = Matrix3(n * gap * D, 0, 0, 0, n * gap * D, 0, 0, 0, 3 * D)
    mat = scene.material(3.2e9, 0.5, RHO)
    ids = []
    for k in range(n * n):
        c = np.array([(k % n + 0.5) * gap * D, (k // n + 0.5) * gap * D, 1.5 * D])
        c[:2] += rng.uniform(-2e-6, 2e-6, 2)
        c[0] += nudge if k == 0 else 0.0
        pid, _ = sample.insert(template, D, c, sample.random_rotation(rng, 2), mat, RHO, 2, D, clump=clump)
        ids.append(pid)
    O.engines = scene.engines(None, 0.0, safety, dt_update)
    O.cell.velGrad = Matrix3(-0.02, 0.005, 0, 0, 0.01, 0, 0, 0, 0)
    O.dt = 1e-7
    return ids


def run(clump: bool, nudge: float) -> dict:
    ids = build(clump, nudge)
    O.run(STEPS, True)
    s = utils.getStress()
    st = [O.bodies[i].state for i in ids]
    return {"bodies": len(O.bodies), "dt": float(O.dt), "contacts": O.interactions.countReal(),
            "mass": [x.mass for x in st], "inertia": [list(x.inertia) for x in st],
            "stress": [[float(s[i, j]) for j in range(3)] for i in range(3)],
            "pos": [[x.pos[0], x.pos[1]] for x in st], "spin": [x.angVel[2] for x in st]}


if __name__ == "__main__":
    records.write_json(sys.argv[1], {"sphere": run(False, 0.0), "clump": run(True, 0.0), "nudged": run(False, 1e-18),
                                     "steps": STEPS, "d": D})
