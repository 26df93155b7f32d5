"""The snapshot schema (:data:`FIELDS`, data) and the loader of the plain-array snapshots that
:mod:`yade_cases.export` writes against it (no YADE here).

Conventions: SI units, compression positive; the force body 1 exerts on body 2 at a contact is
``fn n + fs``. Counts: S spheres, P particles (clumps and free spheres), C sphere contacts, W walls,
B particle-wall contacts.
"""
from __future__ import annotations

import zipfile
from pathlib import Path

import numpy as np

SCHEMA = 2
#: Schemas :func:`load` still reads: schema 1 came before the periodic cell, so every schema-1
#: snapshot is of a walled scene (``periodic`` 0, ``cell_hsize`` zeros), which is what it is read as.
READS = (1, 2)
#: Every field of a snapshot: name -> (shape, meaning). -1 stands for the count named in the module
#: docstring; the writer (:func:`yade_cases.export.snapshot`) writes exactly these fields.
FIELDS = {
    "schema": ((), "schema version, :data:`SCHEMA`"),
    "time": ((), "simulated time (s)"), "iter": ((), "iteration"), "dt": ((), "time step (s)"),
    "volume": ((), "the sample volume the scene states (m^3; area x thickness in 2D)"),
    "periodic": ((), "1: a periodic cell (branches to the touching image; positions not wrapped), 0: walls"),
    "cell_hsize": ((3, 3), "the periodic cell's hSize, its columns the cell's base vectors (m); zeros without a cell"),
    "sphere_id": ((-1,), "YADE id of each sphere"), "sphere_pos": ((-1, 3), "sphere centres (m)"),
    "sphere_radius": ((-1,), "sphere radii (m)"),
    "sphere_clump": ((-1,), "particle (clump, or the sphere itself) each sphere belongs to"),
    "particle_id": ((-1,), "YADE id of each particle"), "particle_pos": ((-1, 3), "centroids (m)"),
    "particle_mass": ((-1,), "masses (kg)"), "particle_ori": ((-1, 4), "orientation quaternions (w, x, y, z)"),
    "particle_vel": ((-1, 3), "velocities (m/s)"), "particle_angvel": ((-1, 3), "angular velocities (rad/s)"),
    "contact_ids": ((-1, 2), "the two spheres of each contact"),
    "contact_particles": ((-1, 2), "the two particles of each contact"),
    "contact_point": ((-1, 3), "contact points (m)"), "contact_normal": ((-1, 3), "unit normals, body 1 to body 2"),
    "contact_fn": ((-1,), "normal force, compression positive (N)"),
    "contact_fs": ((-1, 3), "shear force on body 2 (N)"),
    "contact_branch": ((-1, 3), "particle 1's centroid to particle 2's (m)"),
    "contact_sphere_branch": ((-1, 3), "sphere 1's centre to sphere 2's (m)"),
    "wall_id": ((-1,), "YADE id of each wall"), "wall_pos": ((-1, 3), "wall positions (m)"),
    "wall_normal": ((-1, 3), "wall normals"), "wall_force": ((-1, 3), "force the particles exert on each wall (N)"),
    "wall_contact_particle": ((-1,), "particle of each particle-wall contact"),
    "wall_contact_point": ((-1, 3), "particle-wall contact points (m)"),
    "wall_contact_force": ((-1, 3), "force on the particle (N)"),
    "wall_contact_branch": ((-1, 3), "particle centroid to the contact point (m)"),
}


class SnapshotError(ValueError):
    """A snapshot that is missing, of another schema, or inconsistent (names the file and the field)."""


def files(folder: str | Path) -> list[Path]:
    """A run folder's snapshots, in the order they were written.

    Parameters
    ----------
    folder : str or pathlib.Path
        A run folder.

    Returns
    -------
    list of pathlib.Path
        Its ``snap_XXX.npz`` files, sorted (at least one).

    Raises
    ------
    SnapshotError
        The folder holds none (named, with the fix: a collected copy under
        ``results/studies/*/runs`` keeps only the small outputs; its snapshots are in the run
        folder under ``$RUNS_ROOT``).
    """
    snaps = sorted(Path(folder).glob("snap_*.npz"))
    if not snaps:
        raise SnapshotError(f"{folder}: no snapshots (snap_XXX.npz); a collected copy (results/studies/*/runs) keeps "
                            "none: give the run folder under $RUNS_ROOT/<scene>/<table>, or run (resume) its table line")
    return snaps


def load(path: str | Path) -> dict[str, np.ndarray]:
    """Read a snapshot; checks the schema, the fields' shapes, finiteness and unit normals.

    Parameters
    ----------
    path : str or pathlib.Path
        A ``snap_XXX.npz`` file.

    Returns
    -------
    dict
        Field name -> array (the fields of ``yade_cases/scene.py``'s docstring, SI units).

    Raises
    ------
    SnapshotError
        Missing file, other schema, missing or malformed field (named).
    """
    path = Path(path)
    if not path.is_file():
        raise SnapshotError(f"{path}: no such snapshot")
    try:
        with np.load(path, allow_pickle=False) as z:
            d = {k: z[k] for k in z.files}
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as err:  # truncated, not an npz, pickled
        raise SnapshotError(f"{path}: unreadable snapshot ({type(err).__name__}: {err}); re-export it or rerun "
                            f"the run from its last good snapshot") from None
    if int(d.get("schema", -1)) not in READS:
        raise SnapshotError(f"{path}: snapshot schema {d.get('schema')} is not {SCHEMA}; re-export it")
    if int(d["schema"]) == 1:  # before periodic cells (:data:`READS`)
        d.update(periodic=np.array(0), cell_hsize=np.zeros((3, 3)))
    for k, (shape, _) in FIELDS.items():
        if k not in d:
            raise SnapshotError(f"{path}: field {k} is missing")
        a = d[k]
        if a.ndim != len(shape) or any(n != s and s != -1 for n, s in zip(a.shape, shape)):
            raise SnapshotError(f"{path}: field {k} has shape {a.shape}, expected {shape} (-1: any length)")
        if a.dtype.kind == "f" and not np.isfinite(a).all():
            raise SnapshotError(f"{path}: field {k} has NaN or infinite values")
    n = len(d["contact_fn"])
    if any(len(d[k]) != n for k in ("contact_ids", "contact_normal", "contact_fs", "contact_branch")):
        raise SnapshotError(f"{path}: contact fields have different lengths")
    if n and np.max(np.abs(np.linalg.norm(d["contact_normal"], axis=1) - 1)) > 1e-9:
        raise SnapshotError(f"{path}: contact normals are not unit vectors")
    if float(d["volume"]) <= 0:
        raise SnapshotError(f"{path}: the sample volume must be positive, got {float(d['volume'])}")
    return d


def contact_forces(d: dict) -> np.ndarray:
    """Force body 1 exerts on body 2 at every contact, ``(C, 3)`` (N).

    Parameters
    ----------
    d : dict
        A snapshot (:func:`load`).

    Returns
    -------
    (C, 3) array
        ``fn n + fs`` (N).
    """
    return d["contact_fn"][:, None] * d["contact_normal"] + d["contact_fs"]
