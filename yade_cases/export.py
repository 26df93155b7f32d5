"""Plain-array snapshots of a YADE scene (runs inside YADE), the one format the analysis reads.

:func:`snapshot` writes one ``.npz`` with exactly the fields of :data:`analysis.snapshot.FIELDS`
(the schema, as data, which the analysis reads back and checks).

Conventions: SI units; compression positive for ``contact_fn``; the force body 1 exerts on body 2
is ``fn n + fs`` (YADE's ``normalForce + shearForce``; body 1 gets the opposite). In a periodic
cell (``O.periodic``) the branch vectors go to body 2's image that touches body 1, pos2 + hSize
cellDist - pos1 (YADE's convention), and the snapshot records the cell (``periodic``, ``cell_hsize``);
positions are YADE's, which a periodic cell does not wrap (continuous displacements).
"""
from __future__ import annotations

import io

import numpy as np
from yade import O
from yade.wrapper import Box, Facet, Sphere, Wall

from analysis.snapshot import FIELDS, SCHEMA
from shapes import records

__all__ = ["SCHEMA", "snapshot", "vec"]

def vec(v):
    """A YADE vector as three plain floats (``__getitem__`` directly: three times faster than
    ``v[k]`` on minieigen's vectors, which matters in loops over every contact)."""
    g = v.__getitem__
    return [float(g(0)), float(g(1)), float(g(2))]


def snapshot(path, volume: float, walls=()):
    """Write the current scene's state to ``path`` (atomically); ``walls``: ids of wall bodies."""
    spheres = [b for b in O.bodies if b is not None and isinstance(b.shape, Sphere)]
    parent = {b.id: (b.clumpId if b.isClumpMember else b.id) for b in spheres}
    pids = sorted(set(parent.values()))
    part = {i: O.bodies[i] for i in pids}
    ppos = {i: np.array(vec(part[i].state.pos)) for i in pids}
    spos = {b.id: vec(b.state.pos) for b in spheres}
    cids, cpart, cpt, cn, cfn, cfs, cdist, wcp, wcpt, wcf = [], [], [], [], [], [], [], [], [], []
    periodic = bool(O.periodic)
    wall_set = set(walls)
    for it in O.interactions:  # one pass: raw per-contact values, arithmetic in numpy afterwards
        if not it.isReal:
            continue
        a, b = it.id1, it.id2
        geom, phys = it.geom, it.phys
        if a in parent and b in parent:
            n = geom.normal
            cids.append((a, b))
            cpart.append((parent[a], parent[b]))
            cpt.append(vec(geom.contactPoint))
            cn.append(vec(n))
            cfn.append(float(phys.normalForce.dot(n)))  # YADE: normalForce = kn un n, un > 0 in compression
            cfs.append(vec(phys.shearForce))
            if periodic:
                cdist.append(list(it.cellDist))
        elif (a in wall_set or b in wall_set) and (a in parent or b in parent):  # particle-wall contact
            f = vec(phys.normalForce + phys.shearForce)
            sph = b if b in parent else a
            wcp.append(parent[sph])
            wcpt.append(vec(geom.contactPoint))
            wcf.append(f if sph == b else [-x for x in f])  # YADE: body 2 gets normalForce + shearForce
    cp = np.array(cpart, int).reshape(-1, 2)
    ci = np.array(cids, int).reshape(-1, 2)
    pp = lambda ids: np.array([ppos[i] for i in ids]).reshape(-1, 3)  # noqa: E731
    sp = lambda ids: np.array([spos[i] for i in ids], float).reshape(-1, 3)  # noqa: E731
    cell = np.array([[float(O.cell.hSize[r, c]) for c in range(3)] for r in range(3)]) if periodic else np.zeros((3, 3))
    shift = np.asarray(cdist, float).reshape(-1, 3) @ cell.T if periodic else 0.0  # hSize cellDist per contact
    cbr, csbr = pp(cp[:, 1]) + shift - pp(cp[:, 0]), sp(ci[:, 1]) + shift - sp(ci[:, 0])
    wcb = np.array(wcpt, float).reshape(-1, 3) - pp(wcp)  # from the particle's centroid to the contact
    wpos, wn, wf = [], [], []
    for w in walls:
        b = O.bodies[w]
        wpos.append(vec(b.state.pos))
        if isinstance(b.shape, Wall):
            nrm = [0.0, 0.0, 0.0]
            nrm[b.shape.axis] = float(b.shape.sense or 1)
        elif isinstance(b.shape, (Box, Facet)):
            nrm = vec(b.state.ori * (0, 0, 1))
        else:
            nrm = [np.nan] * 3
        wn.append(nrm)
        wf.append(vec(O.forces.f(w)))
    arr = lambda x, shape: np.asarray(x, float).reshape(shape)  # noqa: E731
    fields = dict(schema=SCHEMA, time=float(O.time), iter=O.iter, dt=float(O.dt), volume=float(volume),
             periodic=int(periodic), cell_hsize=cell,
             sphere_id=np.array([b.id for b in spheres], int),
             sphere_pos=arr([vec(b.state.pos) for b in spheres], (-1, 3)),
             sphere_radius=arr([b.shape.radius for b in spheres], (-1,)),
             sphere_clump=np.array([parent[b.id] for b in spheres], int),
             particle_id=np.array(pids, int), particle_pos=arr([ppos[i] for i in pids], (-1, 3)),
             particle_mass=arr([part[i].state.mass for i in pids], (-1,)),
             particle_ori=arr([[part[i].state.ori[k] for k in (3, 0, 1, 2)] for i in pids], (-1, 4)),
             particle_vel=arr([vec(part[i].state.vel) for i in pids], (-1, 3)),
             particle_angvel=arr([vec(part[i].state.angVel) for i in pids], (-1, 3)),
             contact_ids=ci, contact_particles=cp,
             contact_point=arr(cpt, (-1, 3)), contact_normal=arr(cn, (-1, 3)), contact_fn=arr(cfn, (-1,)),
             contact_fs=arr(cfs, (-1, 3)), contact_branch=arr(cbr, (-1, 3)), contact_sphere_branch=arr(csbr, (-1, 3)),
             wall_id=np.array(list(walls), int), wall_pos=arr(wpos, (-1, 3)), wall_normal=arr(wn, (-1, 3)),
             wall_force=arr(wf, (-1, 3)),
             wall_contact_particle=np.array(wcp, int), wall_contact_point=arr(wcpt, (-1, 3)),
             wall_contact_force=arr(wcf, (-1, 3)), wall_contact_branch=arr(wcb, (-1, 3)))
    assert set(fields) == set(FIELDS), sorted(set(fields) ^ set(FIELDS))  # the schema is the analysis's
    buf = io.BytesIO()
    np.savez(buf, **fields)
    return records.write_bytes(path, buf.getvalue())


