"""``scripts/export-vtk RUN_DIR [--out DIR]``: every snapshot of a run as VTK files for ParaView
(no YADE; reads the ``snap_XXX.npz`` files through :mod:`analysis.snapshot`).

For snapshot ``snap_XXX.npz`` it writes, in ``DIR`` (default ``RUN_DIR/vtk``), unstructured grids
(``.vtu``, written with ``meshio``):

- ``spheres_XXX.vtu`` -- one vertex per sphere; point data ``radius`` (m), ``sphere_id``,
  ``clump_id`` (the particle it belongs to), ``displacement`` (m, from the first snapshot, by
  sphere id; zero for a sphere absent from it) and ``velocity`` (m/s, the rigid-body velocity of
  its particle at the sphere's centre, ``v + omega x (x - x_c)``). In ParaView: Glyph, sphere,
  scale by ``radius``, scale factor 2 (the glyph's default size is a diameter of 1);
- ``particles_XXX.vtu`` -- one vertex per particle (clump or free sphere) at its centroid; point
  data ``particle_id``, ``mass`` (kg), ``velocity`` (m/s), ``angular_velocity`` (rad/s),
  ``orientation`` (the quaternion w, x, y, z), ``axis_1``..``axis_3`` (the body frame's axes, unit
  vectors: glyph them as arrows) and ``displacement`` (m, from the first snapshot);
- ``contacts_XXX.vtu`` -- one line per contact between the two spheres' centres; cell data
  ``fn`` (N, compression positive), ``fs`` (N, the shear force on body 2), ``force`` (``fn n +
  fs``), ``normal`` (unit, from body 1 to body 2) and ``particles`` (the two particle ids);
- ``walls_XXX.vtu`` -- each wall as a rectangle in its plane (through ``wall_pos``, normal
  ``wall_normal``) covering the spheres' bounding box, with cell data ``wall_id``, ``normal`` and ``force`` (N, exerted by the
  particles); a snapshot of a periodic cell (``periodic`` 1; ``cell_hsize`` (3, 3), the cell's base
  vectors as columns, origin 0) gets the cell as a hexahedron instead.

and one ``.pvd`` series per kind (``spheres.pvd``, ...), whose time is the snapshot's ``time`` (s):
ParaView opens a ``.pvd`` as one time-dependent data set.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

from shapes import records

from . import snapshot

__all__ = ["KINDS", "rotation_matrices", "sphere_velocities", "spheres_mesh", "particles_mesh", "contacts_mesh",
           "walls_mesh", "export_run", "pvd_text", "record_picture"]

#: The files written per snapshot, in order.
KINDS = ("spheres", "particles", "contacts", "walls")


def rotation_matrices(q: np.ndarray) -> np.ndarray:
    """Rotation matrices of unit quaternions.

    Parameters
    ----------
    q : (P, 4) array
        Quaternions (w, x, y, z); normalised here.

    Returns
    -------
    (P, 3, 3) array
        ``R[p] @ v`` turns a body-frame vector into the global frame; column j is axis j + 1.
    """
    q = np.asarray(q, float) / np.linalg.norm(q, axis=1, keepdims=True)
    w, x, y, z = q.T
    return np.stack([np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
                     np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
                     np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1)], 1)


def _index(ids: np.ndarray, wanted: np.ndarray, what: str) -> np.ndarray:
    """Positions of the ``wanted`` ids in ``ids`` (raises naming ``what`` when one is missing)."""
    where = {int(i): k for k, i in enumerate(ids)}
    missing = [int(i) for i in wanted if int(i) not in where]
    if missing:
        raise snapshot.SnapshotError(f"{what}: id {missing[0]} is not in the snapshot")
    return np.array([where[int(i)] for i in wanted], dtype=np.int64)


def sphere_velocities(d: dict) -> np.ndarray:
    """Velocity of every sphere's centre, ``(S, 3)`` (m/s): its particle's ``v + omega x (x - x_c)``."""
    k = _index(d["particle_id"], d["sphere_clump"], "sphere_clump")
    arm = d["sphere_pos"] - d["particle_pos"][k]
    return d["particle_vel"][k] + np.cross(d["particle_angvel"][k], arm)


def _displacement(ids, pos, first_ids, first_pos) -> np.ndarray:
    """``pos (N, 3)`` minus the position of the same id in the first snapshot (zero for an id
    absent from it), m."""
    where = {int(i): k for k, i in enumerate(first_ids)}
    k = np.array([where.get(int(i), -1) for i in ids], dtype=np.int64)
    out = np.zeros((len(ids), 3))
    out[k >= 0] = pos[k >= 0] - first_pos[k[k >= 0]]
    return out


def spheres_mesh(d: dict, first: dict):
    """The spheres of snapshot ``d`` (displacements from snapshot ``first``) as a ``meshio.Mesh``."""
    import meshio
    n = len(d["sphere_id"])
    return meshio.Mesh(d["sphere_pos"].astype(float), [("vertex", np.arange(n).reshape(-1, 1))], point_data={
        "radius": d["sphere_radius"].astype(float), "sphere_id": d["sphere_id"].astype(np.int64),
        "clump_id": d["sphere_clump"].astype(np.int64), "velocity": sphere_velocities(d),
        "displacement": _displacement(d["sphere_id"], d["sphere_pos"], first["sphere_id"], first["sphere_pos"])})


def particles_mesh(d: dict, first: dict):
    """The particles (clumps and free spheres) of ``d`` at their centroids as a ``meshio.Mesh``."""
    import meshio
    n = len(d["particle_id"])
    rot = rotation_matrices(d["particle_ori"]) if n else np.zeros((0, 3, 3))
    return meshio.Mesh(d["particle_pos"].astype(float), [("vertex", np.arange(n).reshape(-1, 1))], point_data={
        "particle_id": d["particle_id"].astype(np.int64), "mass": d["particle_mass"].astype(float),
        "velocity": d["particle_vel"].astype(float), "angular_velocity": d["particle_angvel"].astype(float),
        "orientation": d["particle_ori"].astype(float), **{f"axis_{j + 1}": rot[:, :, j] for j in range(3)},
        "displacement": _displacement(d["particle_id"], d["particle_pos"], first["particle_id"], first["particle_pos"])})


def contacts_mesh(d: dict):
    """The contacts of ``d`` as lines between the two spheres' centres (a ``meshio.Mesh``); across a
    periodic boundary from sphere 1 to the image of sphere 2 that touches it (``contact_sphere_branch``)."""
    import meshio
    k = _index(d["sphere_id"], d["contact_ids"].reshape(-1), "contact_ids").reshape(-1, 2)
    c = len(k)
    first = d["sphere_pos"][k[:, 0]].astype(float)
    pts = np.stack([first, first + d["contact_sphere_branch"]], axis=1).reshape(-1, 3)
    cd = {"fn": d["contact_fn"].astype(float), "fs": d["contact_fs"].astype(float),
          "force": snapshot.contact_forces(d), "normal": d["contact_normal"].astype(float),
          "particles": d["contact_particles"].astype(np.int64)}
    return meshio.Mesh(pts, [("line", np.arange(2 * c).reshape(c, 2))], cell_data={k: [v] for k, v in cd.items()})


def _rectangle(point, normal, lo, hi) -> np.ndarray:
    """Corners ``(4, 3)`` of the rectangle in the plane through ``point`` with ``normal`` that
    covers the box ``[lo, hi]`` seen along the normal (centred on the box's projection, 5 % wider)."""
    n = normal / np.linalg.norm(normal)
    a = np.cross(n, [1.0, 0, 0] if abs(n[0]) < 0.9 else [0, 1.0, 0])
    a /= np.linalg.norm(a)
    b = np.cross(n, a)
    centre = (lo + hi) / 2
    centre = centre - np.dot(centre - point, n) * n
    box = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]) - centre
    ha, hb = 1.05 * np.abs(box @ a).max(), 1.05 * np.abs(box @ b).max()
    return np.array([centre + sa * ha * a + sb * hb * b for sa, sb in ((-1, -1), (1, -1), (1, 1), (-1, 1))])


def walls_mesh(d: dict):
    """The walls of ``d`` as rectangles spanning the sample (or its periodic cell as a hexahedron)."""
    import meshio
    if int(d.get("periodic", 0)):
        h = np.asarray(d["cell_hsize"], float)
        corners = np.array([h @ np.array(c, float) for c in
                            ((0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1))])
        return meshio.Mesh(corners, [("hexahedron", np.arange(8).reshape(1, 8))])
    ids = d.get("wall_id", np.zeros(0, int))
    pos, nor = d.get("wall_pos", np.zeros((0, 3))), d.get("wall_normal", np.zeros((0, 3)))
    r = d["sphere_radius"][:, None]
    lo, hi = (d["sphere_pos"] - r).min(axis=0), (d["sphere_pos"] + r).max(axis=0)
    pts = np.concatenate([_rectangle(p, n, lo, hi) for p, n in zip(pos, nor)]) if len(ids) else np.zeros((0, 3))
    cd = {"wall_id": ids.astype(np.int64), "normal": nor.astype(float),
          "force": d.get("wall_force", np.zeros((len(ids), 3))).astype(float)}
    return meshio.Mesh(pts, [("quad", np.arange(4 * len(ids)).reshape(-1, 4))], cell_data={k: [v] for k, v in cd.items()})


def pvd_text(entries: list[tuple[float, str]]) -> str:
    """A ParaView collection: ``entries`` of (time in s, file name relative to the .pvd)."""
    rows = "".join(f'    <DataSet timestep="{t!r}" part="0" file={quoteattr(f)}/>\n' for t, f in entries)
    return ('<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">\n'
            f"  <Collection>\n{rows}  </Collection>\n</VTKFile>\n")


def _write_vtu(path: Path, mesh) -> None:
    """Write a mesh as binary VTU, atomically (through a temporary name beside it)."""
    import meshio
    records.files._atomic(path, lambda tmp: meshio.write(tmp, mesh, file_format="vtu", binary=True))


def export_run(run_dir: str | Path, out: str | Path | None = None) -> dict[str, list[Path]]:
    """Write the VTK files of every snapshot of a run and one ``.pvd`` series per kind.

    Parameters
    ----------
    run_dir : str or pathlib.Path
        A run folder holding ``snap_XXX.npz`` files.
    out : str or pathlib.Path, optional
        Output folder; default ``run_dir/vtk``.

    Returns
    -------
    dict
        Kind (:data:`KINDS`) -> the files written, the ``.pvd`` last.
    """
    run_dir = Path(run_dir)
    snaps = snapshot.files(run_dir)
    out = Path(out) if out is not None else run_dir / "vtk"
    first = snapshot.load(snaps[0])
    written = {k: [] for k in KINDS}
    for path in snaps:
        d = snapshot.load(path)
        stem = path.stem[len("snap_"):]
        meshes = {"spheres": spheres_mesh(d, first), "particles": particles_mesh(d, first),
                  "contacts": contacts_mesh(d), "walls": walls_mesh(d)}
        for kind, mesh in meshes.items():
            f = out / f"{kind}_{stem}.vtu"
            _write_vtu(f, mesh)
            written[kind].append((float(d.get("time", 0.0)), f))
    result = {}
    for kind, items in written.items():
        pvd = records.write_text(out / f"{kind}.pvd", pvd_text([(t, f.name) for t, f in items]))
        result[kind] = [f for _, f in items] + [pvd]
    return result


def record_picture(png: str | Path, run_dir: str | Path, made_by: str) -> Path:
    """Give a picture made from a run's VTK files (by ParaView) its provenance, as every figure
    under ``results/`` has: ``made_by`` in the PNG's ``Software`` text, and ``provenance.json``
    beside it naming the run's snapshots and the ParaView script with their hashes. Returns the
    provenance file."""
    from PIL import Image, PngImagePlugin
    png, run_dir = Path(png), Path(run_dir)
    info = PngImagePlugin.PngInfo()
    info.add_text("Software", made_by)
    with Image.open(png) as im:
        im.load()
        records.files._atomic(png, lambda tmp: im.save(tmp, format="PNG", pnginfo=info))
    return records.write_json(png.parent / "provenance.json", records.provenance(
        [*sorted(run_dir.glob("snap_*.npz")), records.REPO / "scripts" / "paraview" / "screenshot.py"],
        {"run": str(run_dir.resolve()), "picture": png.name}))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="scripts/export-vtk", description=__doc__.splitlines()[0].strip("`"))
    ap.add_argument("run_dir")
    ap.add_argument("--out", help="output folder (default RUN_DIR/vtk)")
    ap.add_argument("--record-picture", metavar="PNG", help="only give PNG (made from the run's VTK files) its provenance")
    a = ap.parse_args(argv)
    if a.record_picture:
        print(f"export-vtk: {record_picture(a.record_picture, a.run_dir, 'scripts/paraview-view')}", file=sys.stderr)
        return 0
    try:
        res = export_run(a.run_dir, a.out)
    except snapshot.SnapshotError as err:
        print(f"export-vtk: {err}", file=sys.stderr)
        return 2
    n = len(res["spheres"]) - 1
    print(f"export-vtk: {n} snapshots -> {res['spheres'][-1].parent}/{{{','.join(KINDS)}}}.pvd", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
