"""Sample preparation (runs inside YADE): particle templates, seeded clouds, insertion, and the
cache of compacted samples.

Templates: ``"spheres"`` (one sphere; a disc in 2D), or clump templates of the library written by
``scripts/make-clumps`` (one ``.npz`` per grain; a folder means every ``.npz`` in it; several,
comma-separated; relative paths are taken from the repository root). Each template is scaled to unit equivalent diameter (3D: the sphere of its
union's volume; 2D: the disc of its union's area), so that a size distribution is one of
equivalent diameters, the same for clumps and their sphere control.

2D (``dim=2``): discs are spheres in the plane z = 0 with 3 degrees of freedom (x, y, rotation
about z, ``blockedDOFs="zXY"``); their mass is that of a disc of thickness ``thickness``: rho *
area * t, polar inertia rho * t * J (J of the disc union), so that stresses are forces over
(length x t). The inertia is set isotropic, J about every axis (:func:`planar`: YADE integrates a
body with a blocked rotation component by component in the global frame).

Cloud: particles on a lattice of cells one largest bounding diameter wide, each at a random place
within its cell (no overlap by construction, no lattice columns), random orientations,
equivalent diameters uniform in d50 (1 +- spread), all drawn from one seeded generator. The
compaction is the scene's (:meth:`yade_cases.scene.Scene.prepare`), and :func:`cached` saves the compacted sample under ``$SAMPLES_ROOT`` (default
``runs/samples``) keyed by the hash of everything that made it, so that runs and tests sharing a
sample do not rebuild it.
"""
from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np
from yade import O, utils
from yade.minieigenHP import Vector3

from shapes import records
from shapes.clumps import library
from shapes.clumps import sphere_union
from yade_cases import runfolder


class SampleError(ValueError):
    """A template specification that cannot be used (names it and the fix)."""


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


def _sphere_template(dim: int) -> dict:
    r = 0.5
    if dim == 2:
        area, j = math.pi * r ** 2, math.pi * r ** 4 / 2
        moments = np.array([j / 2, j / 2, j])
    else:
        area = 4 / 3 * math.pi * r ** 3
        moments = np.full(3, 0.4 * area * r ** 2)
    return {"name": "sphere", "positions": np.zeros((1, 3)), "radii": np.array([r]), "volume": area,
            "moments": moments, "bound": r, "hash": "sphere", "path": None}


def load_templates(spec: str, dim: int) -> list[dict]:
    """Templates scaled to unit equivalent diameter: dicts with ``name``, ``positions`` (n, 3)
    about the centroid in the principal frame, ``radii`` (n,), ``volume`` (unit density; area in
    2D), ``moments`` (3,) principal inertia at unit density (2D: per unit thickness, in-plane
    moments J/2), ``bound`` (bounding radius), ``hash`` and ``path``."""
    if spec == "spheres":
        return [_sphere_template(dim)]
    try:
        paths = library.template_paths(spec)
    except ValueError as err:
        raise SampleError(str(err)) from None
    out = []
    for p in paths:
        t = library.load(p)
        if int(t["dim"]) != dim:
            raise SampleError(f"template {p} is {t['dim']}D but the scene is {dim}D; use a {dim}D library")
        if dim == 2:
            d_eq = math.sqrt(4 * t["volume"] / math.pi)
            j = float(t["principal_moments"][2]) / d_eq ** 4
            moments = np.array([j / 2, j / 2, j])
            volume = t["volume"] / d_eq ** 2
        else:
            d_eq = (6 * t["volume"] / math.pi) ** (1 / 3)
            moments = np.asarray(t["principal_moments"], float) / d_eq ** 5
            volume = t["volume"] / d_eq ** 3
        pos, radii = np.asarray(t["positions"], float) / d_eq, np.asarray(t["radii"], float) / d_eq
        out.append({"name": p.stem, "positions": pos, "radii": radii, "volume": volume, "moments": moments,
                    "bound": float(np.max(np.linalg.norm(pos, axis=1) + radii)), "hash": records.sha256(p),
                    "path": str(p)})
    return out


def random_rotation(rng: np.random.Generator, dim: int) -> np.ndarray:
    """A uniformly random rotation (3, 3): about z in 2D, on SO(3) in 3D (normalised Gaussian quaternion)."""
    if dim == 2:
        a = rng.uniform(0, 2 * math.pi)
        return np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]])
    w, x, y, z = (q := rng.normal(size=4)) / np.linalg.norm(q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def cloud(n: int, templates: list[dict], d50: float, spread: float, counts, rng: np.random.Generator, dim: int):
    """Seeded particles on a lattice.

    Parameters
    ----------
    counts : cells along each axis, one of them None (it grows to hold n), (dim,).

    Returns
    -------
    list of (template index, equivalent diameter (m), centre (3,), rotation (3, 3)), and the
    lattice's upper corner (3,) (m; the lower corner is the origin).
    """
    d = d50 * rng.uniform(1 - spread, 1 + spread, n)
    which = rng.integers(len(templates), size=n)
    cell = 1.05 * 2 * max(t["bound"] for t in templates) * d50 * (1 + spread)
    counts = list(counts)
    free = counts.index(None)
    fixed = int(np.prod([c for c in counts if c is not None]))
    counts[free] = int(math.ceil(n / fixed))
    out = []
    for k in range(n):
        idx = np.unravel_index(k, counts[::-1])[::-1]  # first axis fastest
        room = cell - 2 * templates[which[k]]["bound"] * d[k]  # jitter within the cell: no lattice columns
        centre = np.zeros(3)
        centre[:dim] = (np.array(idx) + 0.5) * cell + rng.uniform(-room / 2, room / 2, dim)
        out.append((int(which[k]), float(d[k]), centre, random_rotation(rng, dim)))
    hi = np.zeros(3)
    hi[:dim] = np.array(counts) * cell
    return out, hi


def is_sphere(template: dict) -> bool:
    """Whether a template is one sphere at its centroid (``spheres``, or a library's disc such as
    seed 2's circular grain): :func:`insert` makes it a YADE sphere, not a one-sphere clump. The two
    are the same particle (mass, inertia, contacts), but YADE integrates a clump and its member as
    two bodies: NewtonIntegrator took 0.68-1.03 ms a step for 2000 one-sphere clumps against
    0.31-0.36 for 2000 spheres here."""
    return len(template["radii"]) == 1 and bool(np.allclose(template["positions"], 0.0, atol=1e-9))


def insert(template: dict, d: float, centre, rotation, mat: int, density: float, dim: int, thickness: float,
           clump: bool = False):
    """Append one particle (a sphere, or a clump with the union's mass and inertia).

    Returns (particle id, clump checks or None); ``thickness`` (m) is used in 2D only. ``clump``
    makes a clump of a one-sphere template all the same (as the runs did before
    :func:`is_sphere`; ``yade_cases/sphere_or_clump_check.py`` compares the two).
    """
    centres = np.asarray(centre) + d * template["positions"] @ rotation.T
    radii = d * template["radii"]
    t = thickness if dim == 2 else d
    scale = d ** 2 * t if dim == 2 else d ** 3  # volume scale: area x thickness in 2D
    moments = template["moments"] * scale * d ** 2
    if is_sphere(template) and not clump:  # a one-sphere clump would cost YADE two bodies (the clump and its member)
        pid = O.bodies.append(utils.sphere(tuple(centres[0]), float(radii[0]), material=mat))
        st = O.bodies[pid].state
        if dim == 2 or template["name"] != "sphere":  # the template's mass and inertia, as a clump's
            st.mass = density * template["volume"] * scale
            if dim == 3:  # in 2D: planar()
                st.inertia = Vector3(*map(float, density * moments))
        checks = None
    else:
        mass = {"volume": template["volume"] * scale, "centroid": np.asarray(centre, float),
                "inertia": rotation @ np.diag(moments) @ rotation.T}
        pid, _, checks = insert_clump(centres, radii, mat, density, mass=mass)
    if dim == 2:
        planar(pid, density * moments[2])
    return pid, checks


def planar(pid: int, polar: float) -> None:
    """Give particle ``pid`` of a 2D scene its three degrees of freedom (x, y and the rotation about
    z: ``blockedDOFs="zXY"``) and the inertia (J, J, J), J = ``polar`` its polar moment (kg m^2).

    A body with a blocked rotation takes NewtonIntegrator's spherical integrator, which divides each
    *global* torque component by the same component of ``state.inertia``, a vector YADE otherwise
    reads in the body's own frame. A clump whose members lie on one line has two equal principal
    moments in 3D, and YADE's frame puts the plane's normal on either of its two short axes: seed
    2's two-sphere clumps had it on the body's y axis in 86-89 % of 2000, so with the lamina's
    moments (J/2 about an in-plane axis, J about the normal) their rotation in the plane was
    integrated with J/2. An isotropic inertia reads the same in every frame (the kinetic energy too).
    The tilts' moments are never integrated (blocked), and set to J they do not limit
    GlobalStiffnessTimeStepper, which does not know blocked degrees of freedom: a tilt's rotational
    stiffness is at most the in-plane rotation's (contact normals in the plane), where the lamina's
    J/2 made the blocked tilts give the discs' step (1.80e-7 s at 1.6 MPa against 2.02e-7 from
    the rotation in the plane)."""
    st = O.bodies[pid].state
    st.blockedDOFs = "zXY"
    st.inertia = Vector3(polar, polar, polar)


def populate(templates, particles, mat: int, density: float, dim: int, thickness: float, stretch=(1.0, 1.0, 1.0)):
    """Insert a :func:`cloud` (centres multiplied by ``stretch``, (3,), to spread a lattice over a
    box without overlap). Returns the particle ids and the largest offset between YADE's clump
    position and the union's centroid, over the particle's equivalent diameter."""
    ids, worst = [], 0.0
    for k, d, c, rot in particles:
        pid, checks = insert(templates[k], d, np.asarray(c) * stretch, rot, mat, density, dim, thickness)
        ids.append(pid)
        worst = max(worst, checks["centroid_offset"] / d) if checks else worst
    return ids, worst


def solid_volume(templates, particles, dim: int, thickness: float) -> float:
    """Volume of the particles (m^3; area x thickness in 2D), overlaps within clumps counted once."""
    return float(sum(templates[k]["volume"] * (d ** 2 * thickness if dim == 2 else d ** 3) for k, d, _, _ in particles))


def cached(kind: str, key: dict, build, compact, adopt=lambda meta: None) -> dict:
    """Load the compacted sample made with ``key`` if it is cached, else make it and cache it:
    ``build()`` the fresh scene (returns a JSON-able dict: body ids, sizes...) and
    ``compact(resumed, suspend)`` it.

    ``key`` must hold everything that changes the sample; the hashes of this module, of
    the scenes' modules (``yade_cases/*.py``) and the build's precision are added. A compaction
    that a signal stops calls ``suspend()``, which saves the partly compacted scene and its dict
    beside the cache (``<kind>-<hash>.partial.*``); the next call with the same key loads them,
    gives the dict to ``adopt(dict)`` and calls ``compact(True, suspend)`` to go on (the scene's
    engines are the saved ones), so a long preparation is never lost. Such a sample is one of the
    same distribution, not the same bits as an uninterrupted one: YADE saves no potential
    interactions, so the contact list comes back in another order and the sums of forces differ
    in their last digits (measured: 150 discs in the cell, porosity 0.159 against 0.162), as for
    a resumed loading; the dict's ``prep_resumed_at`` lists the iterations it went on from. The
    dict is stored beside the state with ``prep_iterations`` (the compaction's steps, over all
    its calls). Returns that dict with ``cache`` = ``hit`` or ``miss`` and ``sample_file``.
    """
    import yade.math
    code = {p.name: records.sha256(p) for p in sorted(Path(__file__).parent.glob("*.py"))
            if p.name not in ("launcher.py", "table.py")}  # the scenes' code (not the pure table tools)
    full = {**key, "code": code, "digits10": yade.math.getDigits10(1)}  # a state of one precision build only
    h = records.sha256_text(json.dumps(full, sort_keys=True, default=records._plain))[:16]
    root = records.samples_root()
    state, meta = root / f"{kind}-{h}.yade.gz", root / f"{kind}-{h}.json"
    if state.is_file() and meta.is_file():
        O.load(str(state))
        info = json.loads(meta.read_text())["sample"]
        print(f"[sample] {kind}: loaded the cached sample {state}", flush=True)
        return {**info, "cache": "hit", "sample_file": str(state)}
    part_state, part_meta = root / f"{kind}-{h}.partial.yade.gz", root / f"{kind}-{h}.partial.json"
    resumed = part_state.is_file() and part_meta.is_file()
    if resumed:
        O.load(str(part_state))
        info = json.loads(part_meta.read_text())["sample"]
        info["prep_resumed_at"] = info.get("prep_resumed_at", []) + [O.iter]
        adopt(info)
        print(f"[sample] {kind}: goes on with the preparation saved in {part_state} at iteration {O.iter}", flush=True)
    else:
        info = runfolder.plain_numbers(build())

    def suspend():
        records.write_json(part_meta, {"key": full, "sample": info})
        runfolder.save_state(part_state)
    compact(resumed, suspend)
    info["prep_iterations"] = O.iter
    runfolder.save_state(state)
    records.write_json(meta, {"key": full, "sample": info})
    for f in (part_state, part_meta):
        f.unlink(missing_ok=True)
    O.load(str(state))  # continue from the file, as a cache hit does: the two runs are then the same bits
    return {**info, "cache": "miss", "sample_file": str(state)}
