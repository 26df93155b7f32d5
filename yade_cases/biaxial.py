"""Drained biaxial compression (seed 2): 2D discs or disc clumps, and a 3D variant (sigma_2 = sigma_3).

Run: ``yade -n -x -j1 yade_cases/biaxial.py [RUN_DIR]`` with the parameters below at their
defaults or from a table line (``YADE_BATCH=table:LINE``; the run folder is then
``$RUNS_ROOT/<table>/<description>``).

Set-up (SPEC section 5): a box of height:width 2:1 (axial axis y; in 3D also depth = width),
rigid frictionless walls (``Wall``), no gravity. 2D: particles in the x-y plane with three
degrees of freedom, stresses = wall force / (wall length x thickness t = d50). Particles: the
templates (``spheres`` or clump-library files, :mod:`yade_cases.sample`), equivalent diameters
uniform in d50 (1 +- spread).

1. Preparation (cached, :func:`yade_cases.sample.cached`): a seeded lattice cloud, every wall
   servo-held at sigma_3 with the preparation friction (``state``: ``dense`` -> 0, ``loose`` -> mu)
   until each stress is within 1 % of sigma_3 and the unbalanced force ratio below 0.01.
2. Shearing: friction mu; the top wall moves down at the axial strain rate of the inertial number
   asked, I = rate d50 sqrt(rho / sigma_3); the lateral walls (x, and z in 3D) keep sigma_3 by the
   servo of :func:`yade_cases.scene.servo_velocity`, to the axial strain asked.

Contact stiffness: E = ``young`` (Pa), one value for a whole study, chosen so that the mean
overlap / d50 < 0.5 % at its highest stress (1000 x that stress; the summary reports the overlap).
With E proportional to sigma_3 instead, the dimensionless problem would not depend on sigma_3 at
all (runs at sigma and 4 sigma give the same bits), and no pressure effect could show. Time step: :func:`yade_cases.scene.time_step` with the safety factor
``safety``. Refused up front: E / sigma_3 below the stated limit, or more than ``max_steps``
steps. Guards: :func:`yade_cases.scene.guard` at every history row (with the energy balance of
:class:`yade_cases.scene.Energy`, tracked from the start of shearing, once 10 % of the strain is
done). ``wall_stiffness``: the walls' E over the grains'.
Outputs (:class:`yade_cases.scene.Run`): ``params.json``, ``history.csv``, ``snap_XXX.npz`` and
``snap_XXX.yade.gz`` at equal strain increments, ``summary.json``, ``provenance.json``.
"""
import math
import sys
from pathlib import Path

import numpy as np
from yade import O, utils
from yade.wrapper import PyRunner

from yade_cases import sample, scene, strength

P = scene.parameters(n=400, dim=2, templates="spheres", d50=1e-3, spread=0.2, sigma3=100e3, mu=0.5, state="dense",
                     young=1e8, density=2650.0, inertial=1e-3, strain=0.3, damping=0.2,
                     safety=scene.SAFETY, servo_gain=0.5, servo_integral=0.01, prep_max_iterations=2_000_000, snapshots=10, history_every=200, seed=1, crosscheck=0,
                     wall_stiffness=1.0, max_steps=50_000_000, prep_safety=0.0, prep_damping=-1.0)
# prep_safety (when > 0) and prep_damping (when >= 0): the preparation's own time-step safety and damping,
# so that runs differing only in the shearing's share one prepared sample (the convergence study's
# paired mode); by default the preparation uses the shearing's.
PREP_SAFETY = P["prep_safety"] if P["prep_safety"] > 0 else P["safety"]
PREP_DAMPING = P["prep_damping"] if P["prep_damping"] >= 0 else P["damping"]
out = scene.run_dir(P) if len(sys.argv) < 2 else Path(sys.argv[1])
DIM, D50 = int(P["dim"]), P["d50"]
THICK = D50  # 2D: disc thickness (stress = force / (length x THICK))
AXIAL, LATERAL = 1, (0,) if DIM == 2 else (0, 2)
AXES = (0, 1) if DIM == 2 else (0, 1, 2)
YOUNG = P["young"]
MU_PREP = {"dense": 0.0, "loose": P["mu"]}.get(P["state"])
if MU_PREP is None:
    raise SystemExit(f"state={P['state']!r}: use 'dense' (compaction without friction) or 'loose' (with mu)")
run = scene.Run("biaxial", P, out)


def extent(ax):
    """Distance between the two walls normal to axis ``ax`` (m); 2D depth is the thickness."""
    if DIM == 2 and ax == 2:
        return THICK
    return float(O.bodies[W["hi"][ax]].state.pos[ax] - O.bodies[W["lo"][ax]].state.pos[ax])


def area(ax):
    return math.prod(extent(a) for a in range(3) if a != ax)


def stress(ax):
    """Compressive stress on the upper wall normal to ``ax`` (Pa)."""
    return float(O.forces.f(W["hi"][ax])[ax]) / area(ax)


def volume():
    return math.prod(extent(a) for a in range(3))


SERVO = {}  # integral terms per axis (in run.state once shearing starts, so that a restart keeps them)


def move(ax, target, v_max):
    """Servo the upper wall normal to ``ax`` toward ``target`` stress."""
    v = scene.servo_velocity(stress(ax) * area(ax), target * area(ax), scene.contact_stiffness(W["hi"][ax]),
                             P["servo_gain"], v_max, SERVO.setdefault(str(ax), {}), P["servo_integral"])
    vel = [0.0, 0.0, 0.0]
    vel[ax] = v
    O.bodies[W["hi"][ax]].state.vel = vel


def build():
    """Cloud, walls, time step, and isotropic compaction at sigma_3 with the preparation friction."""
    global W
    O.reset()
    rng = np.random.default_rng(int(P["seed"]))
    templates = sample.load_templates(P["templates"], DIM)
    mat = scene.material(YOUNG, friction=MU_PREP, density=P["density"])
    wall_mat = scene.material(YOUNG * P["wall_stiffness"], friction=0.0, density=P["density"])
    counts = (None, 2 * math.ceil(math.sqrt(P["n"] / 2))) if DIM == 2 else (None, None, None)
    if DIM == 3:
        side = math.ceil((P["n"] / 2) ** (1 / 3))
        counts = (side, None, side)
    particles, hi = sample.cloud(int(P["n"]), templates, D50, P["spread"], counts, rng, DIM)
    ids, worst = sample.populate(templates, particles, mat, P["density"], DIM, THICK)
    W = {"lo": {}, "hi": {}}
    for ax in AXES:
        W["lo"][ax] = O.bodies.append(utils.wall(0.0, axis=ax, sense=1, material=wall_mat))
        W["hi"][ax] = O.bodies.append(utils.wall(float(hi[ax]), axis=ax, sense=-1, material=wall_mat))
    scene.undamped([*W["lo"].values(), *W["hi"].values()])
    O.dt = scene.time_step(PREP_SAFETY)
    scene.check_inputs(run, YOUNG, P["sigma3"], steps_needed(), P["max_steps"])
    sample.compact(run, scene.engines(damping=PREP_DAMPING, walls=True, after=[PyRunner(command="compact()", iterPeriod=1)]))
    return {"mat": mat, "ids": ids, "walls": W, "dt": O.dt, "solid_volume": sample.solid_volume(templates, particles, DIM, THICK),
            "templates": [t["name"] for t in templates], "template_paths": [t["path"] for t in templates if t["path"]],
            "worst_centroid_offset_over_d": worst, "prep_iterations": O.iter}


def compact():
    v_max = 1e-3 * D50 / O.dt
    for ax in AXES:
        move(ax, P["sigma3"], v_max)
    if O.iter % 1000 == 0:
        bounds = [[O.bodies[W[s][a]].state.pos[a] if a in W[s] else 0.0 for a in range(3)] for s in ("lo", "hi")]
        scene.prep_guard(*bounds, D50, P["sigma3"], volume(), int(P["prep_max_iterations"]))
    if O.iter % 100 == 0 and sample.settled(run.label, max(abs(stress(ax) / P["sigma3"] - 1) for ax in AXES)):
        O.pause()


def steps_needed():
    """Steps of the shearing stage at this time step."""
    return P["strain"] / (P["inertial"] * math.sqrt(P["sigma3"] / P["density"]) / D50) / O.dt


def _walls(meta):
    return {side: {int(a): i for a, i in meta["walls"][side].items()} for side in ("lo", "hi")}


if run.resumed:
    W = _walls(run.state["sample"])
else:
    key = {k: P[k] for k in ("n", "dim", "d50", "spread", "sigma3", "state", "young", "density", "wall_stiffness",
                             "servo_gain", "servo_integral", "seed", "mu")} | {"damping": PREP_DAMPING, "safety": PREP_SAFETY}
    key["templates"] = [t["hash"] for t in sample.load_templates(P["templates"], DIM)]
    meta = sample.cached("biaxial", key, build)
    W = _walls(meta)
    if PREP_SAFETY != P["safety"]:
        O.dt = scene.time_step(P["safety"])  # the shearing's own step
    scene.set_friction(meta["mat"], P["mu"])
    run.state.update(sample=meta, ref={str(a): extent(a) for a in range(3)}, it0=O.iter, eps1_next=0.0,
                     porosity0=1 - meta["solid_volume"] / volume(), servo={})
SERVO = run.state["servo"]
IDS = set(run.state["sample"]["ids"])
REF = {int(a): v for a, v in run.state["ref"].items()}
scene.check_inputs(run, YOUNG, P["sigma3"], steps_needed(), P["max_steps"])
RATE = P["inertial"] * math.sqrt(P["sigma3"] / P["density"]) / D50  # axial strain rate (1/s)
O.bodies[W["hi"][AXIAL]].state.vel = tuple(-RATE * REF[AXIAL] if a == AXIAL else 0.0 for a in range(3))


def strains():
    return {a: (REF[a] - extent(a)) / REF[a] for a in range(3)}


WALL_IDS = set(W["lo"].values()) | set(W["hi"].values())
ENERGY = scene.Energy(run.state.setdefault("energy", {}), sorted(WALL_IDS))


def record():
    e = strains()
    s1, s3 = stress(AXIAL), stress(0)
    lw = -scene.love_weber(volume(), branch="centroid")
    row = {"eps1": e[AXIAL], "eps3": e[0], "eps2": e[2] if DIM == 3 else 0.0, "eps_v": sum(e[a] for a in AXES),
           "sigma1": s1, "sigma3": s3, "sigma2": stress(2) if DIM == 3 else float("nan"),
           "stress_ratio": (s1 - s3) / (s1 + s3), "sxx": lw[0, 0], "syy": lw[1, 1], "szz": lw[2, 2], "sxy": lw[0, 1],
           "volume": volume(), "porosity": 1 - run.state["sample"]["solid_volume"] / volume(),
           "coordination": scene.coordination(len(IDS)), "unbalanced": utils.unbalancedForce(),
           "inertial_number": RATE * D50 * math.sqrt(P["density"] / (0.5 * (s1 + s3))),
           "kinetic_energy": utils.kineticEnergy(), **ENERGY.balance()}
    if P.get("crosscheck"):
        row["getstress_error"] = float(np.max(np.abs(scene.love_weber(volume(), branch="body")
                                                     - np.array(utils.getStress(volume()))))) / P["sigma3"]
    run.record(row, "shear", e[AXIAL], P["strain"], row["stress_ratio"])
    return row


def control():
    ENERGY.step()  # before the walls' velocities change
    v_max = 1e-3 * D50 / O.dt
    for ax in LATERAL:
        move(ax, P["sigma3"], v_max)
    eps1 = strains()[AXIAL]
    if (O.iter - run.state["it0"]) % int(P["history_every"]) == 0 or eps1 >= P["strain"]:
        row = record()
        lo = [O.bodies[W["lo"][a]].state.pos[a] if a in W["lo"] else 0.0 for a in range(3)]
        hi = [O.bodies[W["hi"][a]].state.pos[a] if a in W["hi"] else 0.0 for a in range(3)]
        bad = scene.guard(lo, hi, D50, P["sigma3"], volume(),
                          energy_error=row["energy_balance_error"] if eps1 > 0.1 * P["strain"] else None)
        if bad:
            return run.finish(f"stopped at iteration {O.iter}, axial strain {eps1:.4f}: {bad}", inputs=())
    if eps1 >= run.state["eps1_next"] - 1e-12:
        run.state["eps1_next"] += P["strain"] / P["snapshots"]
        run.snapshot(volume(), walls=sorted(WALL_IDS))
    if eps1 >= P["strain"]:
        finish()


def finish():
    rows = run.rows
    col = lambda k: np.array([r[k] for r in rows], float)  # noqa: E731
    summary = strength.summarise(col("eps1"), col("stress_ratio"), col("eps_v"), "biaxial")
    lateral = [col("sigma3")] + ([col("sigma2")] if DIM == 3 else [])
    summary.update(sigma3_max_error=float(max(np.max(np.abs(s / P["sigma3"] - 1)) for s in lateral)),
                   **scene.overlaps_over_d50(D50), porosity0=run.state["porosity0"],
                   inertial_number_max=float(col("inertial_number").max()), dt=O.dt, safety=P["safety"],
                   sample_cache=run.state["sample"]["cache"], n_particles=len(IDS), steps=O.iter - run.state["it0"],
                   energy_balance_error=rows[-1]["energy_balance_error"],
                   kinetic_energy_ratio_max=float(col("kinetic_energy").max() / (P["sigma3"] * rows[0]["volume"])))
    run.finish("done", summary, inputs=run.state["sample"]["template_paths"])


run.go(scene.engines(damping=P["damping"], walls=True, energy=True, after=[PyRunner(command="control()", iterPeriod=1)]), steps_needed)  # control() pauses the scene at the end
