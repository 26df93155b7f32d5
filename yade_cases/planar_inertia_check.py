"""A 2D particle turns in the plane with its polar moment, and the time step comes from its three
degrees of freedom only (:func:`yade_cases.sample.planar`).

Run: ``yade -n -x -j1 yade_cases/planar_inertia_check.py OUT.json``. Three parts, each on seed 2's
circular grain (a sphere), elongated2 (two spheres on a line) and the rhombus (four in a plane):

- ``spin``: 12 grains at random orientations, far apart, each under a torque T about z, no
  damping, a fixed step: after k steps each spins at k dt T / J (J the template's polar moment),
  as the grains are now inserted, and as they were before (the union's inertia read in YADE's body
  frame, ``before``), with the share of grains whose frame has its z axis off the plane's normal;
- ``step``: the 10 x 10 lattice of ``yade_cases/sphere_or_clump_check.py``, spaced by the grain's
  bounding diameter (no grain touching) and compressed in the plane by 12 % (at :data:`SQUEEZE`),
  safety 0.5, the step recomputed every step: YADE's step against the
  one computed here over the particles' free degrees of freedom only, c min(sqrt(m / k_xy),
  sqrt(J / k_rz)) (c = 1.41044 safety, YADE's constant), and what the blocked tilts would give
  with the lamina's moments, J/2, in their place;
- ``tilts``: the same lattice at the fixed step 1e-7 s twice (1500 steps), with the tilt moments J
  and with the lamina's J/2: the grains' positions and spins (the tilts are never integrated:
  equal bits);
- ``frames``: for each of seed 2's eight shapes, the share of 500 grains at random orientations
  whose YADE frame has its z axis off the plane's normal.

``yade -n -x -j1 yade_cases/planar_inertia_check.py OUT.json --state FILE`` instead reads a saved 2D
scene (a run's snapshot ``snap_*.yade`` or a cached sample): YADE's step, the step the time stepper
takes from each axis, the free degrees of freedom's, and the share of its clumps with the frame off
the normal.
"""
import math
import sys
from pathlib import Path

import numpy as np
from yade import O
from yade.minieigenHP import Matrix3, Vector3

from shapes import records
from yade_cases import sample, scene
from yade_cases.sphere_or_clump_check import CIRCLE, D, RHO, STEPS, build

GRAINS = {"circular": CIRCLE, "elongated2": "results/clumps/library_2d/seed2_elongated2.npz",
          "rhombus": "results/clumps/library_2d/seed2_rhombus.npz"}
SPIN_GRAINS, SPIN_STEPS, SPIN_DT, TORQUE, SAFETY = 12, 10, 1e-6, 1e-9, 0.5
#: The lattice's in-plane strain rate (1/s): 12 % over 1500 steps of 1e-7 s.
SQUEEZE = 0.12 / (STEPS * 1e-7)


def template(grain: str) -> dict:
    return sample.load_templates(str(records.REPO / GRAINS[grain]), 2)[0]


def polar(t: dict) -> float:
    """The template's polar moment at D, thickness D (kg m^2)."""
    return RHO * t["moments"][2] * D ** 5


def lamina(pid: int, t: dict, rotation: np.ndarray) -> Vector3:
    """The inertia the grain had before :func:`yade_cases.sample.planar`: the union's principal
    moments (J/2, J/2, J about the template's axes, turned by ``rotation`` (3, 3)) read in YADE's
    body frame, as :func:`yade_cases.sample.insert_clump` sets them (a sphere: the moments as they are)."""
    moments = RHO * t["moments"] * D ** 5
    if not O.bodies[pid].isClump:
        return Vector3(*map(float, moments))
    st = O.bodies[pid].state
    frame = np.array([[st.ori.toRotationMatrix()[i, j] for j in range(3)] for i in range(3)])
    return Vector3(*map(float, np.diag(frame.T @ rotation @ np.diag(moments) @ rotation.T @ frame)))


def spin(grain: str, before: bool) -> dict:
    t = template(grain)
    rng = np.random.default_rng(2)
    O.reset()
    mat = scene.material(3.2e9, 0.5, RHO)
    ids, off = [], 0
    for k in range(SPIN_GRAINS):
        rot = sample.random_rotation(rng, 2)
        pid, _ = sample.insert(t, D, np.array([3 * D * k, 0, 0]), rot, mat, RHO, 2, D)
        ids.append(pid)
        z = O.bodies[pid].state.ori.toRotationMatrix()
        off += abs(z[2, 2]) < 0.5
        if before:
            O.bodies[pid].state.inertia = lamina(pid, t, rot)
        O.forces.setPermT(pid, Vector3(0, 0, TORQUE))
    O.engines = [ForceResetter(), NewtonIntegrator(damping=0.0)]
    O.dt = SPIN_DT
    O.run(SPIN_STEPS, True)
    closed = SPIN_STEPS * SPIN_DT * TORQUE / polar(t)
    return {"spin_over_closed_form": [O.bodies[i].state.angVel[2] / closed for i in ids],
            "frames_off_the_normal": int(off)}


def stiffness_sums() -> list:
    """GlobalStiffnessTimeStepper's sums from the contacts now, per particle (a clump with its
    members'): (body, k (3,) translational, k_r (3,) rotational about the global axes)."""
    n = len(O.bodies)
    k, kr = np.zeros((n, 3)), np.zeros((n, 3))
    for i in O.interactions:
        if not i.isReal or i.phys.normalForce.squaredNorm() == 0:
            continue
        nn = np.array([i.geom.normal[j] ** 2 for j in range(3)])
        ks, kn = i.phys.ks, i.phys.kn
        for b, r in ((i.id1, i.geom.refR1), (i.id2, i.geom.refR2)):
            k[b] += nn * (kn - ks) + ks
            kr[b] += ks * r ** 2 * np.array([nn[1] + nn[2], nn[0] + nn[2], nn[0] + nn[1]])
    out = []
    for b in O.bodies:
        if b.isClumpMember or not b.dynamic:
            continue
        ids = [b.id, *b.shape.members.keys()] if b.isClump else [b.id]
        if kr[ids, 2].sum() > 0:
            out.append((b, k[ids].sum(axis=0), kr[ids].sum(axis=0)))
    return out


def polar_now(b) -> float:
    """A body's moment about the global z axis from its inertia as YADE holds it (body axes)."""
    m = b.state.ori.toRotationMatrix()
    return sum(m[2, j] ** 2 * b.state.inertia[j] for j in range(3))


def free_step(safety: float = SAFETY) -> tuple[float, float]:
    """The step c min over the particles of sqrt(m / max(k_x, k_y)) and sqrt(J / k_rz) (the free
    degrees of freedom only, J about the global z axis; c = 1.41044 safety, GlobalStiffnessTimeStepper's
    sqrt(2)), and what the tilts give with the lamina's moments, J/2, in their place."""
    free, tilt = math.inf, math.inf
    for b, kb, krb in stiffness_sums():
        j = polar_now(b)
        free = min(free, b.state.mass / max(kb[0], kb[1]), j / krb[2])
        tilt = min(tilt, 0.5 * j / krb[0], 0.5 * j / krb[1])
    c = 1.41044 * safety
    return c * math.sqrt(free), c * math.sqrt(tilt)


def axis_steps(safety: float) -> dict:
    """The step GlobalStiffnessTimeStepper takes from each axis: translation (its largest
    stiffness) and the rotations, each moment of ``state.inertia`` (body axes) against the
    stiffness about the global axis of the same index, as the stepper reads them (s)."""
    out = dict.fromkeys(("translation", "rotation_x", "rotation_y", "rotation_z"), math.inf)
    for b, kb, krb in stiffness_sums():
        out["translation"] = min(out["translation"], b.state.mass / kb.max())
        for j, a in enumerate("xyz"):
            if krb[j] > 0:
                out[f"rotation_{a}"] = min(out[f"rotation_{a}"], b.state.inertia[j] / krb[j])
    return {a: 1.41044 * safety * math.sqrt(v) for a, v in out.items()}


def frames_off_the_normal() -> int:
    """The clumps whose body frame has no z axis along the plane's normal."""
    return sum(1 for b in O.bodies if b.isClump and abs(b.state.ori.toRotationMatrix()[2, 2]) < 0.5)


def frames(n: int = 500) -> dict:
    """Per seed-2 shape, the share of ``n`` grains at random orientations (far apart, inserted as
    the scenes insert them) whose YADE frame has its z axis off the plane's normal."""
    rng, out = np.random.default_rng(5), {}
    for path in sorted((records.REPO / "results/clumps/library_2d").glob("seed2_*.npz")):
        t = sample.load_templates(str(path), 2)[0]
        O.reset()
        mat = scene.material(3.2e9, 0.5, RHO)
        for k in range(n):
            sample.insert(t, D, np.array([3 * D * k, 0, 0]), sample.random_rotation(rng, 2), mat, RHO, 2, D)
        out[path.stem.removeprefix("seed2_")] = frames_off_the_normal() / n
    return out


def state_steps(path: str) -> dict:
    """For a saved 2D scene (a run's snapshot or sample): YADE's step, the step per axis as the
    time stepper reads it, the free degrees of freedom's, and the share of clumps whose frame is off
    the normal (the figures of docs/methods.md, sections 9.2 and 9.9)."""
    O.load(path)
    safety = scene.find(GlobalStiffnessTimeStepper).timestepSafetyCoefficient
    clumps = sum(1 for b in O.bodies if b.isClump)
    free, tilt = free_step(safety)
    return {"state": records.portable_path(Path(path)), "dt": float(O.dt), "safety": safety,
            "axis_steps": axis_steps(safety), "free_dof_dt": free, "lamina_tilt_dt": tilt,
            "frames_off_the_normal": frames_off_the_normal() / clumps if clumps else 0.0}


def lattice(grain: str, safety: float | None, dt_update: int = 1) -> list[int]:
    """The lattice, spaced by the grain's bounding diameter, under :data:`SQUEEZE`."""
    ids = build(False, 0.0, grain=GRAINS[grain], safety=safety, dt_update=dt_update, gap=2 * template(grain)["bound"])
    h = O.cell.hSize
    O.cell.hSize = Matrix3(h[0, 0], 0, 0, 0, h[1, 1], 0, 0, 0, 10 * D)  # room in z for the collider's swept bounds
    O.cell.velGrad = Matrix3(-SQUEEZE, 0, 0, 0, -SQUEEZE, 0, 0, 0, 0)
    return ids


def squeeze(strain: float = 0.12, block: int = 10) -> None:
    """Run until the lattice's cell has shrunk by ``strain`` in the plane."""
    start = O.cell.hSize[0, 0]
    while O.cell.hSize[0, 0] > (1 - strain) * start:
        O.run(block, True)


def step(grain: str) -> dict:
    lattice(grain, SAFETY)
    squeeze()
    free, tilt = free_step()
    return {"dt": float(O.dt), "free_dof_dt": free, "lamina_tilt_dt": tilt, "rotation_cap": scene.rotation_cap(),
            "contacts": O.interactions.countReal()}


def tilts(grain: str, as_lamina: bool) -> dict:
    ids = lattice(grain, None)
    O.dt = 1e-7
    if as_lamina:
        for pid in ids:
            st = O.bodies[pid].state
            st.inertia = Vector3(0.5 * st.inertia[2], 0.5 * st.inertia[2], st.inertia[2])
    squeeze()
    st = [O.bodies[i].state for i in ids]
    return {"pos": [[x.pos[0], x.pos[1]] for x in st], "spin": [x.angVel[2] for x in st]}


if __name__ == "__main__":
    if len(sys.argv) > 3 and sys.argv[2] == "--state":
        records.write_json(sys.argv[1], state_steps(sys.argv[3]))
        sys.exit(0)
    out = {"frames": frames()}
    for g in GRAINS:
        a, b = tilts(g, False), tilts(g, True)
        out[g] = {"spin": spin(g, False), "before": spin(g, True), "step": step(g),
                  "tilts_equal": a == b, "max_spin": float(np.abs(a["spin"]).max())}
    records.write_json(sys.argv[1], out)
