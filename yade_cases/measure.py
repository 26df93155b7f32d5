"""Measurements of a running YADE scene: particles, Love-Weber stress, coordination, overlaps and
the energy balance (runs inside YADE). Each is a loop over bodies or interactions in Python, so
the scenes call them at their own cadence (history rows, snapshots), never every step.
"""
from __future__ import annotations

import numpy as np
from yade import O, utils
from yade.minieigenHP import Matrix3, Vector3
from yade.wrapper import InteractionLoop, Law2_ScGeom_FrictPhys_CundallStrack, Sphere

from yade_cases.export import vec

__all__ = ["particles", "image_shift", "love_weber", "coordination", "overlaps_over_d50", "Energy"]


def particles() -> dict[int, list]:
    """Particle id (clump or free sphere) -> its member spheres (bodies)."""
    out: dict[int, list] = {}
    for b in O.bodies:
        if b is not None and isinstance(b.shape, Sphere):
            out.setdefault(b.clumpId if b.isClumpMember else b.id, []).append(b)
    return out



def _parents() -> dict:
    """Sphere id -> its particle's id (the clump's, or its own)."""
    return {b.id: (b.clumpId if b.isClumpMember else b.id) for b in O.bodies
            if b is not None and isinstance(b.shape, Sphere)}


_ZERO = Vector3(0, 0, 0)


def image_shift(i):
    """The shift of body 2 of interaction ``i`` to its image that touches body 1 (m): in a periodic
    cell ``hSize * cellDist`` (YADE's convention: the branch from 1 to 2 is pos2 + hSize cellDist -
    pos1, as in ``getStress`` and ``PeriTriaxController``), else zero."""
    if not O.periodic:
        return _ZERO
    c = i.cellDist
    return O.cell.hSize * Vector3(c[0], c[1], c[2])


def love_weber(volume: float, branch: str = "centroid", parent: dict | None = None, pairs: set | None = None) -> np.ndarray:
    """Average stress of the contacts, (3, 3) (Pa, YADE's sign: tension positive).

    ``branch="body"``: sum over all real interactions of f (x1 - x2) / V with the two bodies'
    positions, YADE's ``getStress`` definition (walls included, member spheres' own centres).
    ``branch="centroid"``: the sample's stress: particle contacts with the branch between the
    particles' centroids (clump centroids) and boundary contacts with the branch from the
    particle's centroid to the contact point, so that it balances the walls' forces.
    The sum runs in minieigen's C++ vector arithmetic (one Python iteration per contact).
    In a periodic cell body 2 is taken at its image that touches body 1 (:func:`image_shift`).
    ``parent`` (:func:`_parents`) may be passed in; ``pairs``, a set, collects the touching particle
    pairs on the way (what :func:`coordination` counts), so that one pass serves both.
    """
    parent = _parents() if parent is None else parent
    pos = {b.id: b.state.pos for b in O.bodies if b is not None}
    s = Matrix3.Zero
    for i in O.interactions:
        if not i.isReal:
            continue
        ph = i.phys
        f = ph.normalForce + ph.shearForce  # on body 2
        a, b = i.id1, i.id2
        if branch != "centroid":
            arm = pos[b] + image_shift(i) - pos[a]
        elif a in parent and b in parent:
            arm = pos[parent[b]] + image_shift(i) - pos[parent[a]]
            if pairs is not None:
                pairs.add((parent[a], parent[b]) if parent[a] < parent[b] else (parent[b], parent[a]))
        elif b in parent:
            arm = pos[parent[b]] - i.geom.contactPoint
        else:
            arm = i.geom.contactPoint - pos[parent[a]]
        s = s - f.outer(arm)  # force on 2 along the branch 1 -> 2: compression gives s < 0
    g = s.__getitem__
    return np.array([[float(g((r, c))) for c in range(3)] for r in range(3)]) / volume


def coordination(n_particles: int, pairs: set | None = None) -> float:
    """Contacts per particle, one per touching particle pair (clump multi-contacts merged; wall
    contacts not counted); ``pairs`` as collected by :func:`love_weber` (centroid branches), else
    found here."""
    if pairs is None:
        parent = _parents()
        pairs = {tuple(sorted((parent[i.id1], parent[i.id2]))) for i in O.interactions
                 if i.isReal and i.id1 in parent and i.id2 in parent}
    return 2 * len(pairs) / n_particles


def overlaps_over_d50(d50: float) -> dict:
    """Mean and largest overlap of the particle contacts over d50 (docs/methods.md#91-contact-law-and-stiffness: mean < 0.5 % at the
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



class Energy:
    """Energy balance of a test from its start: work of the boundaries = elastic energy change +
    friction dissipation + damping dissipation + kinetic energy change (J).

    The boundary work is the stress controller's own sum (``TriaxialStressController.externalWork``,
    C++, every step: the force the particles exert on each controlled wall times its displacement,
    so the work on the sample is its negative, ``work_sign`` -1; ``PeriTriaxController.externalWork``
    is the cell's stress power sum(sigma : velGrad) V dt, the work on the sample, ``work_sign`` +1) plus, for bodies moved at a prescribed constant
    velocity (``prescribed``), -v . (integral of their force), integrated by the trapezoid rule over
    the calls of :meth:`tick` (one per history row). The elastic energy and the damping dissipation
    are YADE's (``O.energy``: ``elastPotential``, ``nonviscDamp``), the friction dissipation the
    contact law's own sum (``plasticDissipation()``, with ``traceEnergy``), the kinetic energy
    ``kineticEnergy()``. The scenes start the balance after the loading's first transient
    (:data:`yade_cases.scene.TRANSIENT`): the controller's work is the explicit sum F_n . dx_n, which
    misses 1/2 dF dx on each of the walls' first, large corrections (measured: 2e-5 J in the first
    100 steps of a 150-sphere 3D sample, then increments that match within 1 %). ``state`` is a JSON-able dict (keep it in ``Run.state``): a restart
    continues the sums (the law of a reloaded scene counts from zero again, so what it had
    counted becomes an offset).
    """

    def __init__(self, state: dict, controller, prescribed=(), work_sign: float = -1.0):
        self.state, self.controller, self.prescribed = state, controller, list(prescribed)
        self.work_sign = float(work_sign)
        state.setdefault("prescribed_work", 0.0)
        state["friction_offset"] = state.get("friction_offset", 0.0) + state.get("friction_seen", 0.0)
        state["friction_seen"] = 0.0
        self.law = next(f for e in O.engines if isinstance(e, InteractionLoop) for f in e.lawDispatcher.functors
                        if isinstance(f, Law2_ScGeom_FrictPhys_CundallStrack))

    def _prescribed_power_integrand(self) -> float:
        return float(sum(np.dot(vec(O.forces.f(b)), vec(O.bodies[b].state.vel)) for b in self.prescribed))

    def terms(self) -> dict:
        e = O.energy
        get = lambda k: float(e[k]) if k in e.keys() else 0.0  # noqa: E731
        self.state["friction_seen"] = float(self.law.plasticDissipation())
        return {"elastic": get("elastPotential"), "friction": self.state["friction_offset"] + self.state["friction_seen"],
                "damping": get("nonviscDamp"), "kinetic": float(utils.kineticEnergy())}

    def tick(self, started: bool = True) -> dict:
        """Advance the prescribed bodies' work to now; return :meth:`balance` (zeros until
        ``started``: the balance is counted from then on)."""
        t, p = float(O.time), self._prescribed_power_integrand()
        if not started and "start" not in self.state:
            return {"boundary_work": 0.0, **{f"energy_{k}": 0.0 for k in ("elastic", "friction", "damping", "kinetic")},
                    "energy_balance_error": 0.0}
        if "start" not in self.state:
            self.state.update(start=self.terms(), work0=float(self.controller.externalWork), t=t, p=p)
        self.state["prescribed_work"] -= 0.5 * (p + self.state["p"]) * (t - self.state["t"])
        self.state.update(t=t, p=p)
        return self.balance()

    def balance(self) -> dict:
        """Terms since the start, and the error |W - sum| / max(|W|, sum of magnitudes)."""
        now, start = self.terms(), self.state["start"]
        d = {k: now[k] - start[k] for k in now}
        work = self.work_sign * (float(self.controller.externalWork) - self.state["work0"]) + self.state["prescribed_work"]
        stored = sum(d.values())
        scale = max(abs(work), abs(d["elastic"]) + d["friction"] + d["damping"] + abs(d["kinetic"]), 1e-300)
        return {"boundary_work": work, **{f"energy_{k}": v for k, v in d.items()},
                "energy_balance_error": abs(work - stored) / scale}
