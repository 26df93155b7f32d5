"""Direct shear in a split box (seed 1): 3D clumps of synthesised grains, or spheres as the control.

Run: ``yade -n -x -j1 yade_cases/direct_shear.py [RUN_DIR]`` with the parameters below at their
defaults or from a table line (``YADE_BATCH=table:LINE``; run folder
``$RUNS_ROOT/<table>/<description>``).

Set-up (SPEC section 5): a box L x L (``length`` d50) filled to a height of about ``height`` d50,
rigid walls (``Box`` bodies, thickness d50), no gravity; particles of the templates (``spheres``
or 3D clump-library files, :mod:`yade_cases.sample`), equivalent diameters uniform in
d50 (1 +- spread); the number of particles fills L^2 x height at a solid fraction of 0.6.
Side walls are frictionless, the bottom plate and the top platen rough (mu).

1. Preparation (cached): a seeded lattice cloud in the full-height box; the top platen is
   servo-held at sigma_n with the preparation friction (``state``: ``dense`` -> 0, ``loose`` -> mu)
   until sigma_n is within 1 % and the unbalanced force ratio below 0.01.
2. Shearing: friction mu; the side walls are replaced by two half boxes split at mid-height with a
   gap of ``gap`` d50, each with a flange that closes the opening the shear uncovers. The lower
   half (and the bottom plate) moves along +x at v = 10 I d50 sqrt(sigma_n / rho) / d50 (the
   inertial number I of a shear band ten d50 thick); the upper half is fixed; the top platen keeps
   sigma_n (PI servo on its contact stiffness) and does not move along x; to a shear displacement
   of ``displacement`` x L.

Contact stiffness: E = ``young`` (Pa), one value for a whole study (see ``biaxial.py``).

Recorded: shear force on the upper half (walls and platen) and normal force on the platen, as
tau and sigma_n over the nominal area L^2 (their ratio, tan phi, needs no area correction), shear
and vertical displacement, porosity, coordination, unbalanced force, kinetic energy.
"""
import math
import sys
from pathlib import Path

import numpy as np
from yade import O, utils
from yade.wrapper import PyRunner

from yade_cases import sample, scene, strength

P = scene.parameters(length=10.0, height=5.0, templates="spheres", d50=1e-3, spread=0.2, sigma_n=100e3, mu=0.5,
                     state="dense", young=1e8, density=2650.0, inertial=1e-3, displacement=0.15,
                     gap=0.5, damping=0.2, safety=scene.SAFETY, servo_gain=0.5, servo_integral=0.01, prep_max_iterations=2_000_000, snapshots=10,
                     history_every=200, seed=1)
out = scene.run_dir(P) if len(sys.argv) < 2 else Path(sys.argv[1])
D50 = P["d50"]
L = P["length"] * D50
YOUNG = P["young"]
MU_PREP = {"dense": 0.0, "loose": P["mu"]}.get(P["state"])
if MU_PREP is None:
    raise SystemExit(f"state={P['state']!r}: use 'dense' (compaction without friction) or 'loose' (with mu)")
run = scene.Run("direct_shear", P, out)
TB = D50  # wall thickness


def plate(lo, hi, mat):
    """A fixed (kinematic) box between corners ``lo`` and ``hi`` (m)."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    i = O.bodies.append(utils.box(tuple((lo + hi) / 2), tuple((hi - lo) / 2), fixed=True, material=mat))
    scene.undamped([i])
    return i


def top_z():
    return float(O.bodies[B["top"]].state.pos[2]) - TB / 2


def bottom_z():
    return float(O.bodies[B["bottom"]].state.pos[2]) + TB / 2


def volume():
    return L * L * (top_z() - bottom_z())


def sigma_n():
    return float(O.forces.f(B["top"])[2]) / (L * L)


SERVO = {}


def hold_platen(v_max):
    v = scene.servo_velocity(sigma_n() * L * L, P["sigma_n"] * L * L, scene.contact_stiffness(B["top"]),
                             P["servo_gain"], v_max, SERVO, P["servo_integral"])
    O.bodies[B["top"]].state.vel = (0.0, 0.0, v)


def build():
    """Cloud in the full-height box, then compaction under the top platen at sigma_n."""
    global B
    O.reset()
    rng = np.random.default_rng(int(P["seed"]))
    templates = sample.load_templates(P["templates"], 3)
    mat = scene.material(YOUNG, friction=MU_PREP, density=P["density"])
    rough = scene.material(YOUNG, friction=P["mu"], density=P["density"])
    smooth = scene.material(YOUNG, friction=0.0, density=P["density"])
    spread = P["spread"]
    n = int(round(0.6 * L * L * P["height"] * D50 / (math.pi / 6 * D50 ** 3 * (1 + spread ** 2))))
    cell = 1.05 * 2 * max(t["bound"] for t in templates) * D50 * (1 + spread)
    side = max(1, int(L // cell))
    particles, hi = sample.cloud(n, templates, D50, spread, (side, side, None), rng, 3)
    ids, worst = sample.populate(templates, particles, mat, P["density"], 3, 0.0, stretch=(L / hi[0], L / hi[1], 1.0))
    z_top = float(hi[2])
    B = {"bottom": plate((-TB, -TB, -TB), (L + TB, L + TB, 0), rough),
         "top": plate((0, 0, z_top), (L, L, z_top + TB), rough),
         "prep_sides": [plate((-TB, 0, 0), (0, L, z_top + 2 * TB), smooth), plate((L, 0, 0), (L + TB, L, z_top + 2 * TB), smooth),
                        plate((-TB, -TB, 0), (L + TB, 0, z_top + 2 * TB), smooth),
                        plate((-TB, L, 0), (L + TB, L + TB, z_top + 2 * TB), smooth)]}
    O.dt = scene.time_step(P["safety"])
    sample.compact(run, scene.engines(damping=P["damping"], boxes=True, after=[PyRunner(command="compact()", iterPeriod=1)]))
    return {"mat": mat, "smooth": smooth, "ids": ids, "bodies": B, "dt": O.dt, "n": n,
            "solid_volume": sample.solid_volume(templates, particles, 3, 0.0), "templates": [t["name"] for t in templates],
            "template_paths": [t["path"] for t in templates if t["path"]], "worst_centroid_offset_over_d": worst,
            "prep_iterations": O.iter}


def compact():
    hold_platen(1e-3 * D50 / O.dt)
    if O.iter % 1000 == 0:
        scene.prep_guard([-L, -L, bottom_z()], [2 * L, 2 * L, top_z()], D50, P["sigma_n"], volume(), int(P["prep_max_iterations"]))
    if O.iter % 100 == 0 and sample.settled(run.label, abs(sigma_n() / P["sigma_n"] - 1)):
        SERVO.clear()
        O.pause()


def split_box(meta):
    """Replace the preparation's side walls by the two half boxes (ids of the lower and upper parts)."""
    smooth = meta["smooth"]
    for i in meta["bodies"]["prep_sides"]:
        O.bodies.erase(i)
    zb, zt = bottom_z(), top_z()
    zs, g = 0.5 * (zb + zt), P["gap"] * D50
    reach = (P["displacement"] + 0.05) * L  # flanges cover the opening the shear uncovers
    lower = [plate((-TB, 0, zb - TB), (0, L, zs - g / 2), smooth), plate((L, 0, zb - TB), (L + TB, L, zs - g / 2), smooth),
             plate((-TB, -TB, zb - TB), (L + TB, 0, zs - g / 2), smooth),
             plate((-TB, L, zb - TB), (L + TB, L + TB, zs - g / 2), smooth),
             plate((-reach, 0, zs - g / 2 - TB), (-TB, L, zs - g / 2), smooth)]
    high = zt + L
    upper = [plate((-TB, 0, zs + g / 2), (0, L, high), smooth), plate((L, 0, zs + g / 2), (L + TB, L, high), smooth),
             plate((-TB, -TB, zs + g / 2), (L + TB, 0, high), smooth),
             plate((-TB, L, zs + g / 2), (L + TB, L + TB, high), smooth),
             plate((L + TB, 0, zs + g / 2), (L + reach, L, zs + g / 2 + TB), smooth)]
    return {"lower": lower + [B["bottom"]], "upper": upper, "split_z": zs}


if run.resumed:
    B = run.state["sample"]["bodies"]
else:
    key = {k: P[k] for k in ("length", "height", "d50", "spread", "sigma_n", "state", "young", "density",
                             "damping", "safety", "servo_gain", "servo_integral", "seed", "mu")}
    key["templates"] = [t["hash"] for t in sample.load_templates(P["templates"], 3)]
    meta = sample.cached("direct_shear", key, build)
    B = meta["bodies"]
    scene.set_friction(meta["mat"], P["mu"])
    halves = split_box(meta)
    run.state.update(sample=meta, halves=halves, x0=O.bodies[B["bottom"]].state.pos[0], z0=top_z(), h0=top_z() - bottom_z(), it0=O.iter, x_next=0.0,
                     servo={}, porosity0=1 - meta["solid_volume"] / volume())
SERVO = run.state["servo"]
IDS = set(run.state["sample"]["ids"])
H = run.state["halves"]
WALLS = sorted(H["lower"] + H["upper"] + [B["top"]])
ENERGY = scene.Energy(run.state.setdefault("energy", {}), WALLS)
V_SHEAR = 10 * P["inertial"] * math.sqrt(P["sigma_n"] / P["density"])  # m/s
for i in H["lower"]:
    O.bodies[i].state.vel = (V_SHEAR, 0.0, 0.0)


def shear_displacement():
    return O.bodies[B["bottom"]].state.pos[0] - run.state["x0"]


def record() -> dict:
    dx, dz = shear_displacement(), top_z() - run.state["z0"]
    sn = sigma_n()
    tau = sum(O.forces.f(i)[0] for i in H["upper"] + [B["top"]]) / (L * L)
    tau_lower = -sum(O.forces.f(i)[0] for i in H["lower"]) / (L * L)
    lw = -scene.love_weber(volume(), branch="centroid")
    row = {"shear_displacement": dx, "x": dx / L, "vertical_displacement": dz, "dilation": dz / L,
           "tau": tau, "tau_lower": tau_lower, "sigma_n": sn, "stress_ratio": tau / sn if sn > 0 else float("nan"),
           "sigma_bottom": -O.forces.f(B["bottom"])[2] / (L * L),
           "sxx": lw[0, 0], "syy": lw[1, 1], "szz": lw[2, 2], "sxz": lw[0, 2],
           "volume": volume(), "porosity": 1 - run.state["sample"]["solid_volume"] / volume(),
           "coordination": scene.coordination(len(IDS)), "unbalanced": utils.unbalancedForce(),
           "inertial_number": V_SHEAR / (10 * D50) * D50 * math.sqrt(P["density"] / max(sn, 1e-30)),
           "kinetic_energy": utils.kineticEnergy(), **ENERGY.balance()}
    run.record(row, "shear", dx / L, P["displacement"], row["stress_ratio"])
    return row


def control():
    ENERGY.step()  # before the platen's velocity changes
    hold_platen(1e-3 * D50 / O.dt)
    x = shear_displacement() / L
    if (O.iter - run.state["it0"]) % int(P["history_every"]) == 0 or x >= P["displacement"]:
        row = record()
        lo = [-L * P["displacement"], 0.0, bottom_z()]
        hi = [L * (1 + P["displacement"]), L, top_z()]
        bad = scene.guard(lo, hi, D50, P["sigma_n"], volume(),
                          energy_error=row["energy_balance_error"] if x > 0.1 * P["displacement"] else None)
        if bad:
            return run.finish(f"stopped at iteration {O.iter}, shear displacement {x:.4f} L: {bad}")
    if x >= run.state["x_next"] - 1e-12:
        run.state["x_next"] += P["displacement"] / P["snapshots"]
        run.snapshot(volume(), walls=WALLS)
    if x >= P["displacement"]:
        finish()


def finish():
    col = lambda k: np.array([r[k] for r in run.rows], float)  # noqa: E731
    summary = strength.summarise(col("x"), col("stress_ratio"), col("dilation"), "shear")
    summary.update(sigma_n_max_error=float(np.max(np.abs(col("sigma_n") / P["sigma_n"] - 1))),
                   **scene.overlaps_over_d50(D50), porosity0=run.state["porosity0"],
                   inertial_number_max=float(col("inertial_number").max()), dt=O.dt, safety=P["safety"],
                   sample_cache=run.state["sample"]["cache"], n_particles=len(IDS), shear_velocity=V_SHEAR,
                   height0=run.state["h0"], steps=O.iter - run.state["it0"],
                   energy_balance_error=run.rows[-1]["energy_balance_error"],
                   kinetic_energy_ratio_max=float(col("kinetic_energy").max() / (P["sigma_n"] * run.rows[0]["volume"])))
    run.finish("done", summary, inputs=run.state["sample"]["template_paths"])


run.go(scene.engines(damping=P["damping"], boxes=True, energy=True, after=[PyRunner(command="control()", iterPeriod=1)]))  # control() pauses the scene at the end
