"""The one module the YADE scenes share (runs inside YADE): parameters from a table line,
materials and contact law, engines, clumps with the union's mass and inertia, the time step from
a stiffness estimate (:func:`time_step`), the wall servo (:func:`servo_velocity`), Love-Weber
stress (:func:`love_weber`), the energy balance (:class:`Energy`), refusals and guards
(:func:`check_inputs`, :func:`guard`, :data:`LIMITS`), the run folder with history, snapshots,
checkpoints, resume, progress lines, summary and benchmark mode (:class:`Run`), and plain-array
snapshots (:func:`snapshot`).

Materials and contact: ``FrictMat`` with the linear law (``Ip2_FrictMat_FrictMat_FrictPhys``,
``Law2_ScGeom_FrictPhys_CundallStrack``: kn = 2 E1 r1 E2 r2 / (E1 r1 + E2 r2), ks = poisson kn,
Coulomb friction). A scene contains only what it needs: :func:`engines` adds no gravity unless asked.

Clumps (:func:`insert_clump`): YADE's ``appendClumped`` with ``discretization=0`` sums the
members' masses and inertias, counting every overlap more than once. Here the clump is appended
with a grid integration (``discretization`` cells across it, so that YADE's body frame is the
union's principal frame to grid accuracy), then its mass and principal inertia are replaced by
the union's (:func:`shapes.clumps.sphere_union.mass_properties`, exact or converged sampling),
expressed in YADE's body frame; the residual checks are returned.

Snapshots: :func:`snapshot` writes one ``.npz`` (schema :data:`SCHEMA`, read by :mod:`analysis.snapshot`):

- ``time``, ``iter``, ``dt`` (s); ``volume`` (m^3, the sample volume the caller states);
- spheres: ``sphere_id`` (S,), ``sphere_pos`` (S, 3), ``sphere_radius`` (S,), ``sphere_clump``
  (S,) id of the clump the sphere belongs to, or its own id for a free sphere;
- particles (clumps and free spheres): ``particle_id`` (P,), ``particle_pos`` (P, 3) centroid,
  ``particle_mass`` (P,), ``particle_ori`` (P, 4) quaternion (w, x, y, z), ``particle_vel`` and
  ``particle_angvel`` (P, 3);
- contacts (real interactions between spheres): ``contact_ids`` (C, 2) sphere ids,
  ``contact_particles`` (C, 2) particle ids, ``contact_point`` (C, 3), ``contact_normal`` (C, 3)
  unit, from body 1 to body 2, ``contact_fn`` (C,) normal force, compression positive (N),
  ``contact_fs`` (C, 3) shear force on body 2 (N), ``contact_branch`` (C, 3) from particle 1's
  centroid to particle 2's (m) and ``contact_sphere_branch`` (C, 3) between the sphere centres;
- walls: ``wall_id`` (W,), ``wall_pos`` (W, 3), ``wall_normal`` (W, 3), ``wall_force`` (W, 3) the
  force the particles exert on each wall (N); particle-wall contacts: ``wall_contact_particle``
  (B,), ``wall_contact_point`` (B, 3), ``wall_contact_force`` (B, 3) the force on the particle,
  ``wall_contact_branch`` (B, 3) from the particle's centroid to the contact point.

Conventions: SI units; compression positive for ``contact_fn``; the force body 1 exerts on body 2
is ``fn n + fs`` (YADE's ``normalForce + shearForce``; body 1 gets the opposite).
"""
from __future__ import annotations

import csv
import io
import json
import math
import os
import sys
import time
from pathlib import Path

import numpy as np
from yade import O, utils
from yade.minieigenHP import Vector3
from yade.wrapper import (Bo1_Box_Aabb, Bo1_Sphere_Aabb, Bo1_Wall_Aabb, Box, Facet, ForceResetter, FrictMat,
                          GlobalStiffnessTimeStepper,
                          Ig2_Box_Sphere_ScGeom, Ig2_Sphere_Sphere_ScGeom, Ig2_Wall_Sphere_ScGeom,
                          InsertionSortCollider, InteractionLoop, Ip2_FrictMat_FrictMat_FrictPhys,
                          Law2_ScGeom_FrictPhys_CundallStrack, NewtonIntegrator, PyRunner, Sphere, Wall)

from shapes import records
from shapes.clumps import sphere_union

_T0 = time.perf_counter()  # the scene's start, for the benchmark's set-up time


def parameters(**defaults) -> dict:
    """The scene's parameters: ``defaults``, overridden by one line of a yade-batch table when
    ``YADE_BATCH=table:LINE`` is set (as ``yade-batch``, ``scripts/slurm-array`` and the tests do).

    Returns a dict of the values, plus ``description`` (the table's, or ``single``) and ``table``
    (the table's stem, or ``single``).
    """
    utils.readParamsFromTable(noTableOk=True, unknownOk=False, **defaults)
    from yade.params import table
    values = {k: getattr(table, k) for k in defaults}
    batch = os.environ.get("YADE_BATCH", "")
    values["table"] = Path(batch.split(":")[0]).stem if batch else "single"
    values["description"] = O.tags["description"] if batch else "single"
    return values


def run_dir(params: dict) -> Path:
    """The run folder: ``$RUNS_ROOT`` (default ``runs/``) / table stem / description."""
    return Path(os.environ.get("RUNS_ROOT", "runs")) / params["table"] / params["description"]


def material(young: float, friction: float, density: float, poisson: float = 0.5) -> int:
    """Append a ``FrictMat`` (E in Pa, friction coefficient mu, density in kg/m^3, ks/kn ratio)."""
    return O.materials.append(FrictMat(young=young, poisson=poisson, frictionAngle=float(np.arctan(friction)),
                                       density=density))


def engines(damping: float = 0.0, gravity=(0.0, 0.0, 0.0), extra=(), walls: bool = False, boxes: bool = False,
            after=(), energy: bool = False) -> list:
    """The engine list: contact detection (sphere-sphere, sphere-wall when ``walls``, sphere-box
    when ``boxes``), the linear law, ``extra`` engines, integration, then ``after`` (a controller
    there sees this step's forces and can save the scene between two steps). ``energy``: YADE
    tracks the elastic energy, friction and damping dissipation (``O.energy``) for :class:`Energy`."""
    if energy:
        O.trackEnergy = True
    bounds, geoms = [Bo1_Sphere_Aabb()], [Ig2_Sphere_Sphere_ScGeom()]
    if walls:
        bounds.append(Bo1_Wall_Aabb())
        geoms.append(Ig2_Wall_Sphere_ScGeom())
    if boxes:
        bounds.append(Bo1_Box_Aabb())
        geoms.append(Ig2_Box_Sphere_ScGeom())
    return [ForceResetter(), InsertionSortCollider(bounds),
            InteractionLoop(geoms, [Ip2_FrictMat_FrictMat_FrictPhys()], [Law2_ScGeom_FrictPhys_CundallStrack(traceEnergy=energy)]),
            *extra, NewtonIntegrator(damping=damping, gravity=gravity), *after]


#: Grid cells across a clump for YADE's own integration (it only sets the body frame here).
DISCRETIZATION = 30


def insert_clump(centres, radii, mat: int, density: float, discretization: int = DISCRETIZATION, mass=None):
    """Append one clump of spheres; set its mass and inertia to those of the union.

    Parameters
    ----------
    centres : (n, 3) member centres (m); radii : (n,) (m).
    mat : YADE material id; density : kg/m^3.
    mass : dict from ``sphere_union.mass_properties`` (computed when None).

    Returns
    -------
    (clump id, member ids, checks) with checks ``member_sum_mass`` (what YADE's default would
    give), ``mass``, ``offdiag_ratio`` and ``centroid_offset`` (m).
    """
    centres, radii = np.asarray(centres, float), np.asarray(radii, float)
    mass = mass or sphere_union.mass_properties(centres, radii)
    spheres = [utils.sphere(tuple(c), float(r), material=mat) for c, r in zip(centres, radii)]
    cid, members = O.bodies.appendClumped(spheres, discretization=discretization)
    state = O.bodies[cid].state
    rot = np.array([[state.ori.toRotationMatrix()[i, j] for j in range(3)] for i in range(3)])
    inertia_body = rot.T @ (density * np.asarray(mass["inertia"])) @ rot
    diag = np.diag(inertia_body)
    state.mass = density * mass["volume"]
    state.inertia = Vector3(*map(float, diag))
    checks = {
        "member_sum_mass": float(density * 4 / 3 * np.pi * np.sum(radii ** 3)),
        "mass": float(state.mass),
        "offdiag_ratio": float(np.max(np.abs(inertia_body - np.diag(diag))) / np.max(diag)),
        "centroid_offset": float(np.linalg.norm(np.array(state.pos) - mass["centroid"])),
    }
    return cid, members, checks


def undamped(ids) -> None:
    """Mark prescribed-motion bodies (walls) as not damped: damping changes nothing on them, but
    YADE would count |F| |v| damping dt of a moving wall as dissipated energy."""
    for i in ids:
        O.bodies[i].state.isDamped = False


def save_state(path) -> Path:
    """Save the whole YADE scene (``O.save``; ``.yade.gz`` or ``.xml.bz2``) atomically, for resuming."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp{''.join(path.suffixes)}")
    O.save(str(tmp))
    os.replace(tmp, path)
    return path


SCHEMA = 1


def _vec(v):
    return [float(v[0]), float(v[1]), float(v[2])]


def snapshot(path, volume: float, walls=()):
    """Write the current scene's state to ``path`` (atomically); ``walls``: ids of wall bodies."""
    spheres = [b for b in O.bodies if b is not None and isinstance(b.shape, Sphere)]
    parent = {b.id: (b.clumpId if b.isClumpMember else b.id) for b in spheres}
    pids = sorted(set(parent.values()))
    part = {i: O.bodies[i] for i in pids}
    ppos = {i: np.array(_vec(part[i].state.pos)) for i in pids}
    cids, cpart, cpt, cn, cfn, cfs, cbr, csbr = [], [], [], [], [], [], [], []
    for it in O.interactions:
        if not it.isReal or it.id1 not in parent or it.id2 not in parent:
            continue
        n = np.array(_vec(it.geom.normal))
        fn_vec = np.array(_vec(it.phys.normalForce))
        fs = np.array(_vec(it.phys.shearForce))
        p1, p2 = parent[it.id1], parent[it.id2]
        cids.append((it.id1, it.id2))
        cpart.append((p1, p2))
        cpt.append(_vec(it.geom.contactPoint))
        cn.append(n)
        cfn.append(float(fn_vec @ n))  # YADE: normalForce = kn un n, un > 0 in compression
        cfs.append(fs)
        cbr.append(ppos[p2] - ppos[p1])
        csbr.append(np.array(_vec(O.bodies[it.id2].state.pos)) - np.array(_vec(O.bodies[it.id1].state.pos)))
    wall_set = set(walls)
    wcp, wcpt, wcf, wcb = [], [], [], []
    for it in O.interactions:  # particle-wall contacts: force on the particle, branch to the contact
        if not it.isReal or not ({it.id1, it.id2} & wall_set) or not ({it.id1, it.id2} & set(parent)):
            continue
        sph = it.id2 if it.id2 in parent else it.id1
        f = np.array(_vec(it.phys.normalForce)) + np.array(_vec(it.phys.shearForce))
        f = f if sph == it.id2 else -f  # YADE: body 2 gets normalForce + shearForce
        pt = np.array(_vec(it.geom.contactPoint))
        wcp.append(parent[sph])
        wcpt.append(pt)
        wcf.append(f)
        wcb.append(pt - ppos[parent[sph]])
    wpos, wn, wf = [], [], []
    for w in walls:
        b = O.bodies[w]
        wpos.append(_vec(b.state.pos))
        if isinstance(b.shape, Wall):
            nrm = [0.0, 0.0, 0.0]
            nrm[b.shape.axis] = float(b.shape.sense or 1)
        elif isinstance(b.shape, (Box, Facet)):
            nrm = _vec(b.state.ori * (0, 0, 1))
        else:
            nrm = [np.nan] * 3
        wn.append(nrm)
        wf.append(_vec(O.forces.f(w)))
    arr = lambda x, shape: np.asarray(x, float).reshape(shape)  # noqa: E731
    buf = io.BytesIO()
    np.savez(buf, schema=SCHEMA, time=float(O.time), iter=O.iter, dt=float(O.dt), volume=float(volume),
             sphere_id=np.array([b.id for b in spheres], int),
             sphere_pos=arr([_vec(b.state.pos) for b in spheres], (-1, 3)),
             sphere_radius=arr([b.shape.radius for b in spheres], (-1,)),
             sphere_clump=np.array([parent[b.id] for b in spheres], int),
             particle_id=np.array(pids, int), particle_pos=arr([ppos[i] for i in pids], (-1, 3)),
             particle_mass=arr([part[i].state.mass for i in pids], (-1,)),
             particle_ori=arr([[part[i].state.ori[k] for k in (3, 0, 1, 2)] for i in pids], (-1, 4)),
             particle_vel=arr([_vec(part[i].state.vel) for i in pids], (-1, 3)),
             particle_angvel=arr([_vec(part[i].state.angVel) for i in pids], (-1, 3)),
             contact_ids=np.array(cids, int).reshape(-1, 2), contact_particles=np.array(cpart, int).reshape(-1, 2),
             contact_point=arr(cpt, (-1, 3)), contact_normal=arr(cn, (-1, 3)), contact_fn=arr(cfn, (-1,)),
             contact_fs=arr(cfs, (-1, 3)), contact_branch=arr(cbr, (-1, 3)), contact_sphere_branch=arr(csbr, (-1, 3)),
             wall_id=np.array(list(walls), int), wall_pos=arr(wpos, (-1, 3)), wall_normal=arr(wn, (-1, 3)),
             wall_force=arr(wf, (-1, 3)),
             wall_contact_particle=np.array(wcp, int), wall_contact_point=arr(wcpt, (-1, 3)),
             wall_contact_force=arr(wcf, (-1, 3)), wall_contact_branch=arr(wcb, (-1, 3)))
    return records.write_bytes(path, buf.getvalue())


# --- contact friction, time step, servo -------------------------------------------------------

def set_friction(mat: int, mu: float) -> None:
    """Set material ``mat``'s friction coefficient to ``mu``, existing contacts included: every real
    interaction gets the smaller of its two bodies' material friction (the rule of
    ``Ip2_FrictMat_FrictMat_FrictPhys``), so frictionless walls stay frictionless."""
    O.materials[mat].frictionAngle = math.atan(mu)
    for i in O.interactions:
        if i.isReal:
            i.phys.tangensOfFrictionAngle = min(math.tan(O.bodies[i.id1].material.frictionAngle),
                                                math.tan(O.bodies[i.id2].material.frictionAngle))


#: Time-step safety factor on the stiffness estimate of :func:`time_step`.
SAFETY = 0.3


def particles() -> dict[int, list]:
    """Particle id (clump or free sphere) -> its member spheres (bodies)."""
    out: dict[int, list] = {}
    for b in O.bodies:
        if b is not None and isinstance(b.shape, Sphere):
            out.setdefault(b.clumpId if b.isClumpMember else b.id, []).append(b)
    return out


def time_step(safety: float = SAFETY) -> float:
    """Stable time step from a stiffness estimate (s).

    Each particle (mass m, smallest principal inertia I, members of largest radius r_max, reach
    rho = largest centre distance + radius from its centroid) gets one contact of the stiffest
    kind this law makes on it, k = 2 E r_max, and dt_p = min(sqrt(m / k), sqrt(I / (k rho^2)))
    (translation and rotation). Returns ``safety * min_p dt_p``; the critical step of a particle
    with z such contacts is 2 dt_p / sqrt(z), so the default 0.3 allows z up to 44.
    """
    dt = math.inf
    for pid, members in particles().items():
        st = O.bodies[pid].state
        k = 2 * max(b.material.young * b.shape.radius for b in members)
        reach = max(np.linalg.norm(np.array(_vec(b.state.pos)) - _vec(st.pos)) + b.shape.radius for b in members)
        dt = min(dt, math.sqrt(st.mass / k), math.sqrt(min(_vec(st.inertia)) / (k * reach ** 2)))
    if not math.isfinite(dt):
        raise RuntimeError("time_step: the scene has no particles")
    return safety * dt


def contact_stiffness(body: int) -> float:
    """Sum of the normal stiffnesses of the real contacts on ``body`` (N/m)."""
    return float(sum(i.phys.kn for i in O.interactions.withBody(body) if i.isReal))


def servo_velocity(force: float, target: float, stiffness: float, gain: float, v_max: float,
                   memory: dict, integral_gain: float = 0.0) -> float:
    """Velocity of a stress-controlled wall, positive away from the sample (m/s): a PI controller.

    The gap error is e = (force - target) / stiffness (the wall displacement that would close the
    force error on its present contact stiffness, N/m); the wall moves by ``gain * e`` per step
    plus the integral term ``integral_gain * sum(e)``, which removes the steady lag of a
    proportional servo behind a sample that keeps dilating or contracting. ``memory`` (a dict,
    kept by the caller across steps and restarts) holds the integral velocity; both terms are
    capped at ``v_max``. With no contact the wall approaches at ``v_max``. ``force`` and
    ``target`` are compressive magnitudes (N).
    """
    if stiffness <= 0:
        return -v_max
    e = (force - target) / stiffness / O.dt
    memory["i"] = float(np.clip(memory.get("i", 0.0) + integral_gain * e, -v_max, v_max))
    return float(np.clip(gain * e + memory["i"], -v_max, v_max))


# --- stress ------------------------------------------------------------------------------------

def love_weber(volume: float, branch: str = "centroid") -> np.ndarray:
    """Average stress of the contacts, (3, 3) (Pa, YADE's sign: tension positive).

    ``branch="body"``: sum over all real interactions of f (x1 - x2) / V with the two bodies'
    positions, YADE's ``getStress`` definition (walls included, member spheres' own centres).
    ``branch="centroid"``: the sample's stress: particle contacts with the branch between the
    particles' centroids (clump centroids) and boundary contacts with the branch from the
    particle's centroid to the contact point, so that it balances the walls' forces.
    """
    parent = {b.id: (b.clumpId if b.isClumpMember else b.id) for b in O.bodies
              if b is not None and isinstance(b.shape, Sphere)}
    s = np.zeros((3, 3))
    for i in O.interactions:
        if not i.isReal:
            continue
        f = np.array(_vec(i.phys.normalForce)) + np.array(_vec(i.phys.shearForce))  # on body 2
        x1, x2 = (np.array(_vec(O.bodies[k].state.pos)) for k in (i.id1, i.id2))
        if branch == "centroid":
            in1, in2 = i.id1 in parent, i.id2 in parent
            if in1 and in2:
                x1, x2 = (np.array(_vec(O.bodies[parent[k]].state.pos)) for k in (i.id1, i.id2))
            elif in2:
                x1, x2 = np.array(_vec(i.geom.contactPoint)), np.array(_vec(O.bodies[parent[i.id2]].state.pos))
            else:
                x1, x2 = np.array(_vec(O.bodies[parent[i.id1]].state.pos)), np.array(_vec(i.geom.contactPoint))
        s -= np.outer(f, x2 - x1)  # force on 2 along the branch 1 -> 2: compression gives s < 0
    return s / volume


# --- energy balance ----------------------------------------------------------------------------

class Energy:
    """Energy balance of a test from its start: work of the boundaries = elastic energy change +
    friction dissipation + damping dissipation + kinetic energy change (J).

    The boundary work is accumulated by :meth:`step` (call it once per step, after the
    integrator, before the walls' velocities change): W += -sum_walls F . v dt, with F the force
    the particles exert on a wall and v its velocity during the step. The elastic energy and the
    damping dissipation are YADE's (``O.energy``: ``elastPotential``, ``nonviscDamp``), the
    friction dissipation the contact law's own sum (``plasticDissipation()``, with
    ``traceEnergy``; engines made with ``energy=True``), the kinetic energy ``kineticEnergy()``.
    ``state`` is a JSON-able dict (keep it in ``Run.state``): a restart continues the sums (the
    law of a reloaded scene counts from zero again, so what it had counted becomes an offset).
    """

    def __init__(self, state: dict, walls):
        self.state, self.walls = state, list(walls)
        state.setdefault("work", 0.0)
        state["friction_offset"] = state.get("friction_offset", 0.0) + state.get("friction_seen", 0.0)
        state["friction_seen"] = 0.0
        self.law = None  # found at the first step, once the engines are in place

    def terms(self) -> dict:
        e = O.energy
        get = lambda k: float(e[k]) if k in e.keys() else 0.0  # noqa: E731
        return {"elastic": get("elastPotential"), "friction": self.state["friction_offset"] + self.state["friction_seen"],
                "damping": get("nonviscDamp"), "kinetic": float(utils.kineticEnergy())}

    def step(self) -> None:
        if self.law is None:
            self.law = next(f for e in O.engines if isinstance(e, InteractionLoop) for f in e.lawDispatcher.functors
                            if isinstance(f, Law2_ScGeom_FrictPhys_CundallStrack))
        self.state["friction_seen"] = float(self.law.plasticDissipation())
        if "start" not in self.state:  # the first step's elastic energy is the stored one
            self.state["start"] = self.terms()
            return
        self.state["work"] -= O.dt * sum(float(np.dot(_vec(O.forces.f(w)), _vec(O.bodies[w].state.vel))) for w in self.walls)

    def balance(self) -> dict:
        """Terms since the start, and the error |W - sum| / max(|W|, sum of magnitudes)."""
        now, start = self.terms(), self.state["start"]
        d = {k: now[k] - start[k] for k in now}
        stored = sum(d.values())
        scale = max(abs(self.state["work"]), abs(d["elastic"]) + d["friction"] + d["damping"] + abs(d["kinetic"]), 1e-300)
        return {"boundary_work": self.state["work"], **{f"energy_{k}": v for k, v in d.items()},
                "energy_balance_error": abs(self.state["work"] - stored) / scale}


# --- refusals and guards -------------------------------------------------------------------------

def refuse(run, reason: str) -> None:
    """End a run before it starts: ``summary.json`` says ``refused: reason`` (exit status 4)."""
    run.finish(f"refused: {reason}")
    run.exit_code = 4
    sys.exit(4)


def check_inputs(run, young: float, stress: float, steps: float, max_steps: float) -> None:
    """Refuse, naming the limit and the fix, a contact stiffness too soft for the stress
    (E / sigma below ``LIMITS['stiffness_ratio']``: overlaps of several per cent) or a run whose
    estimated number of steps exceeds ``max_steps``."""
    ratio = young / stress
    if ratio < LIMITS["stiffness_ratio"]:
        refuse(run, f"E / sigma = {ratio:.3g} is below the limit stiffness_ratio = {LIMITS['stiffness_ratio']:g} "
                    f"(mean overlaps of about {1 / ratio:.1%} of d); raise young to at least {LIMITS['stiffness_ratio'] * stress:.3g} Pa")
    if steps > max_steps:
        refuse(run, f"the test needs about {steps:.3g} steps (time step {O.dt:.3g} s), more than max_steps = {max_steps:.3g}; "
                    "raise max_steps, coarsen the smallest members, or load faster")


# --- guards ------------------------------------------------------------------------------------

#: Stated limits of a stable run; a run that crosses one stops with a message naming it.
LIMITS = {"kinetic_energy": 1e-2,  # kinetic energy / (sigma_ref * V); quasi-static runs stay near the
                                   # affine motion's I^2 (H / d)^2 / 6, about 1e-4; a blow-up grows past any bound
          "overlap": 0.05,         # largest overlap / d50 (a small member sphere overlaps more than its
                                   # size suggests: its stiffness E r is small)
          "escape": 1.0,           # a particle's centroid beyond the box by this many d50
          "stiffness_ratio": 100.0,  # smallest E / sigma accepted (refused below)
          "energy_balance": 0.1}   # largest energy balance error once 10 % of the loading is done


def guard(box_lo, box_hi, d50: float, sigma_ref: float, volume: float, limits=None, energy_error=None) -> str | None:
    """None if the scene is within :data:`LIMITS`, else a message naming the limit crossed
    (``energy_error``: the balance error to check, or None)."""
    lim = {**LIMITS, **(limits or {})}
    pos = np.array([_vec(O.bodies[p].state.pos) + _vec(O.bodies[p].state.vel) for p in particles()])
    if not np.isfinite(pos).all():
        return "non-finite particle position or velocity (NaN or inf)"
    ek = utils.kineticEnergy()
    if not math.isfinite(ek) or ek > lim["kinetic_energy"] * sigma_ref * volume:
        return (f"kinetic energy {ek:.3g} J exceeds the limit kinetic_energy = {lim['kinetic_energy']:g} "
                f"x sigma x V = {lim['kinetic_energy'] * sigma_ref * volume:.3g} J")
    worst = max((i.geom.penetrationDepth for i in O.interactions if i.isReal), default=0.0) / d50
    if worst > lim["overlap"]:
        return f"overlap {worst:.3g} d50 exceeds the limit overlap = {lim['overlap']:g} d50"
    centres = np.array([_vec(O.bodies[p].state.pos) for p in particles()])
    margin = lim["escape"] * d50
    out = (centres < np.asarray(box_lo) - margin) | (centres > np.asarray(box_hi) + margin)
    if out.any():
        k = int(np.argmax(out.any(axis=1)))
        return f"particle {list(particles())[k]} left the box (limit escape = {lim['escape']:g} d50 beyond the walls)"
    if energy_error is not None and energy_error > lim["energy_balance"]:
        return f"energy balance error {energy_error:.3g} exceeds the limit energy_balance = {lim['energy_balance']:g}"
    return None


#: Why the preparation stopped (None while it runs): set by :func:`prep_guard`.
PREP_FAILED = None


def prep_guard(box_lo, box_hi, d50: float, sigma_ref: float, volume: float, max_iterations: int) -> None:
    """:func:`guard` during compaction (kinetic energy not bounded: the cloud is a gas at first),
    and a cap on its length (a sample that never settles, e.g. with too large a time step); on a
    crossed limit, records it in :data:`PREP_FAILED` and pauses the scene."""
    global PREP_FAILED
    bad = guard(box_lo, box_hi, d50, sigma_ref, volume, limits={"kinetic_energy": math.inf})
    if not bad and O.iter > max_iterations:
        bad = (f"the sample did not settle within prep_max_iterations = {max_iterations} (unbalanced force "
               f"{utils.unbalancedForce():.3g}); check the time step (safety) or raise the limit")
    if bad:
        PREP_FAILED = bad
        O.pause()


# --- a test's run folder: history, snapshots, checkpoints, progress, resume, summary -----------

#: Environment variable that makes a run exit after its N-th checkpoint, as if it were killed
#: (the resume test uses it).
INTERRUPT = "YADE_CASES_INTERRUPT_AFTER"


class Run:
    """The run folder of one test, and what the controller must keep across a restart.

    Files: ``params.json``; ``history.csv`` (one row per :meth:`record`); at each
    :meth:`snapshot` ``snap_XXX.npz`` (plain arrays, :func:`snapshot`) and ``snap_XXX.yade.gz``
    (the YADE state) and ``checkpoint.json`` (the controller's ``state`` dict and the history
    length at that moment); at the end ``summary.json`` and ``provenance.json``.

    A run whose folder holds a checkpoint resumes from it (the parameters must equal those in
    ``params.json``); a run whose ``summary.json`` says ``done`` exits at once.
    ``stage``/``strain``/``target`` feed the progress line printed every ``every`` seconds.
    """

    def __init__(self, name: str, params: dict, out, every: float = 5.0):
        self.name, self.P, self.out, self.every = name, params, Path(out), every
        self.state: dict = {"snap": 0}
        self.rows: list[dict] = []
        self.t0, self.last_print, self.exit_code = time.time(), 0.0, 0
        self.resumed = False
        self.git = records.git_commit()  # the code this run starts with (provenance)
        summary, ckpt, saved = self.out / "summary.json", self.out / "checkpoint.json", self.out / "params.json"
        if summary.is_file() and json.loads(summary.read_text()).get("status") == "done":
            print(f"[{self.label}] already done: {summary}", flush=True)
            sys.exit(0)
        plain = json.loads(json.dumps(params, default=records._plain))
        if ckpt.is_file():
            old = json.loads(saved.read_text())
            diff = sorted(k for k in set(old) | set(plain) if old.get(k) != plain.get(k))
            if diff:
                raise SystemExit(f"{self.out}: cannot resume, parameters {diff} differ from {saved}; "
                                 "use another description or delete the folder")
            ck = json.loads(ckpt.read_text())
            O.load(str(self.out / ck["state_file"]))
            self.state = ck["state"]
            self.rows = _read_rows(self.out / "history.csv")[:ck["n_rows"]]
            self.resumed = True
            print(f"[{self.label}] resumed from {ck['state_file']} at iteration {O.iter}", flush=True)
        else:
            records.write_json(saved, plain)

    @property
    def label(self) -> str:
        return f"{self.name} {self.P.get('description', '')}".strip()

    def record(self, row: dict, stage: str, strain: float, target: float, ratio: float) -> None:
        """Append a history row (``wall_seconds`` added); print progress every few seconds."""
        row = {**plain_numbers(row), "wall_seconds": time.time() - self.t0}
        self.rows.append(row)
        now = time.time()
        if now - self.last_print >= self.every:
            self.last_print = now
            el = now - self.t0
            done = strain / target if target else 0.0
            eta = el * (1 - done) / done if done > 0 else float("nan")
            print(f"[{self.label}] {stage}: strain {strain:.4f}/{target:g}, stress ratio {ratio:.3f}, "
                  f"iter {O.iter}, {el:.0f} s elapsed, ETA {eta:.0f} s", flush=True)

    def snapshot(self, volume: float, walls=()) -> None:
        """Write ``snap_XXX.npz`` and ``snap_XXX.yade.gz``, then the checkpoint pointing to them."""
        k = self.state["snap"]
        snapshot(self.out / f"snap_{k:03d}.npz", volume, walls=walls)
        state_file = f"snap_{k:03d}.yade.gz"
        self.state["snap"] = k + 1
        save_state(self.out / state_file)
        records.write_csv(self.out / "history.csv", self.rows)
        records.write_json(self.out / "checkpoint.json", {"state_file": state_file, "n_rows": len(self.rows),
                                                           "iter": O.iter, "state": plain_numbers(self.state)})
        if os.environ.get(INTERRUPT) and self.state["snap"] >= int(os.environ[INTERRUPT]) and not self.resumed:
            print(f"[{self.label}] interrupted after checkpoint {k} ({INTERRUPT})", flush=True)
            os._exit(75)

    def finish(self, status: str, summary: dict | None = None, inputs=()) -> None:
        """Write history, ``summary.json`` (``status`` first) and provenance; pause the scene.
        A status other than ``done`` sets exit code 3 (a batch job fails alone); the last
        checkpoint stays as the last good state."""
        records.write_csv(self.out / "history.csv", self.rows)
        records.write_json(self.out / "summary.json", {"status": status, **plain_numbers(summary or {})})
        prov = records.provenance(inputs, self.P)
        prov["git"] = self.git
        prov["yade"] = {"version": _yade_version(), "threads": O.numThreads, "resumed": self.resumed}
        records.write_json(self.out / "provenance.json", prov)
        self.exit_code = 0 if status == "done" else 3
        print(f"[{self.label}] {status}", flush=True)
        O.pause()


    def go(self, engines: list, steps_needed=None) -> None:
        """Run the test to its end (the controller pauses the scene), then exit with the run's code.

        With ``YADE_CASES_BENCHMARK=N`` in the environment, instead run N steps with these engines
        and N more with only YADE's (the ``PyRunner`` controllers removed), print one JSON line of
        particle-steps per second for both, and exit: the benchmark of our Python engines' cost.
        The line also holds the set-up time (start to here: preparation, consolidation),
        ``steps_needed()`` (the test's remaining steps at this time step, when given) and, for the
        cost study (:mod:`yade_cases.cost`), the time steps YADE's own examples would take here:
        half of ``PWaveTimeStep()`` and ``GlobalStiffnessTimeStepper`` with safety 0.8 (the
        triax-tutorial's), measured after the benchmark steps.
        """
        O.engines = engines
        steps = int(os.environ.get("YADE_CASES_BENCHMARK", "0"))
        if not steps:
            O.run(2_000_000_000, True)
            sys.exit(self.exit_code)
        n = len(particles())
        out = {"scene": self.name, "threads": O.numThreads, "particles": n,
               "spheres": sum(len(m) for m in particles().values()), "steps": steps,
               "setup_seconds": time.perf_counter() - _T0,
               "steps_needed": float(steps_needed()) if steps_needed else None}
        for label, engs in (("with_python", engines), ("yade_only", [e for e in engines if not isinstance(e, PyRunner)])):
            O.engines = engs
            t = time.perf_counter()
            O.run(steps, True)
            out[f"{label}_particle_steps_per_s"] = n * steps / (time.perf_counter() - t)
        out["python_overhead_ratio"] = out["yade_only_particle_steps_per_s"] / out["with_python_particle_steps_per_s"]
        out["dt"] = float(O.dt)
        out["dt_pwave_half"] = 0.5 * float(utils.PWaveTimeStep())
        bare = [e for e in engines if not isinstance(e, PyRunner)]  # our controller would see the new step
        newton = next(k for k, e in enumerate(bare) if isinstance(e, NewtonIntegrator))
        O.engines = [*bare[:newton], GlobalStiffnessTimeStepper(timestepSafetyCoefficient=0.8, timeStepUpdateInterval=1),
                     *bare[newton:]]
        O.run(3, True)
        out["dt_gst_08"] = float(O.dt)
        print("BENCHMARK " + json.dumps(out), flush=True)
        sys.exit(0)


def plain_numbers(v):
    """Plain Python values of a row or summary: YADE's high-precision builds return mpmath numbers."""
    if isinstance(v, (str, bool, int, float, type(None))):
        return v
    if isinstance(v, (list, tuple)):
        return [plain_numbers(x) for x in v]
    if isinstance(v, dict):
        return {k: plain_numbers(x) for k, x in v.items()}
    return float(v)


def _yade_version() -> str:
    import yade.config
    return str(getattr(yade.config, "version", "?"))


def _read_rows(path: Path) -> list[dict]:
    def num(v):
        try:
            return float(v)
        except ValueError:
            return v
    with open(path, newline="") as f:
        return [{k: num(v) for k, v in row.items()} for row in csv.DictReader(f)]


def coordination(n_particles: int) -> float:
    """Contacts per particle, one per touching particle pair (clump multi-contacts merged; wall
    contacts not counted)."""
    parent = {b.id: (b.clumpId if b.isClumpMember else b.id) for b in O.bodies
              if b is not None and isinstance(b.shape, Sphere)}
    pairs = {tuple(sorted((parent[i.id1], parent[i.id2]))) for i in O.interactions
             if i.isReal and i.id1 in parent and i.id2 in parent}
    return 2 * len(pairs) / n_particles


def overlaps_over_d50(d50: float) -> dict:
    """Mean and largest overlap of the particle contacts over d50 (SPEC: mean < 0.5 % at the
    highest stress), and the largest over the smaller sphere's radius (small clump members)."""
    ov, rel = [], []
    for i in O.interactions:
        if i.isReal and all(isinstance(O.bodies[k].shape, Sphere) for k in (i.id1, i.id2)):
            ov.append(i.geom.penetrationDepth / d50)
            rel.append(i.geom.penetrationDepth / min(O.bodies[k].shape.radius for k in (i.id1, i.id2)))
    if not ov:
        return {"mean_overlap_over_d50": float("nan"), "max_overlap_over_d50": float("nan"), "max_overlap_over_radius": float("nan")}
    return {"mean_overlap_over_d50": float(np.mean(ov)), "max_overlap_over_d50": float(np.max(ov)),
            "max_overlap_over_radius": float(np.max(rel))}
