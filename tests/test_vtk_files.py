"""scripts/export-vtk (analysis/vtk_files.py): the VTK files read back (with meshio) equal the
snapshots they come from, on two constructed snapshots with known motion."""
import subprocess
import xml.etree.ElementTree as ET

import meshio
import numpy as np
import pytest

from analysis import snapshot, vtk_files
from shapes.records.paths import REPO


def make_snapshot(shift, angle, t):
    """Two 2-sphere clumps (ids 10, 11) and a free sphere (id 4), turned by ``angle`` about z
    about their own centroids and moved by ``shift``; two contacts, two walls."""
    c, s = np.cos(angle), np.sin(angle)
    rot = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    centres = np.array([[0.0, 0, 0], [3.0, 0, 0], [1.5, 2.0, 0]])
    arms = np.array([[-0.5, 0, 0], [0.5, 0, 0], [-0.5, 0, 0], [0.5, 0, 0], [0, 0, 0]])
    owner = np.array([0, 0, 1, 1, 2])
    pos = centres[owner] + arms @ rot.T + shift
    d = {"schema": np.array(snapshot.SCHEMA), "time": np.array(t), "iter": np.array(100), "dt": np.array(1e-5),
         "volume": np.array(30.0), "periodic": np.array(0), "cell_hsize": np.zeros((3, 3)),
         "sphere_id": np.array([0, 1, 2, 3, 4]), "sphere_pos": pos, "sphere_radius": np.array([0.6, 0.6, 0.5, 0.5, 0.7]),
         "sphere_clump": np.array([10, 10, 11, 11, 4]),
         "particle_id": np.array([10, 11, 4]), "particle_pos": centres + shift, "particle_mass": np.array([2.0, 1.5, 1.0]),
         "particle_ori": np.array([[np.cos(angle / 2), 0, 0, np.sin(angle / 2)]] * 3),
         "particle_vel": np.array([[1.0, 0, 0], [0, 2.0, 0], [0, 0, 0]]),
         "particle_angvel": np.array([[0, 0, 3.0], [0, 0, 0], [0, 0, -1.0]]),
         "contact_ids": np.array([[1, 2], [3, 4]]), "contact_particles": np.array([[10, 11], [11, 4]]),
         "contact_point": (pos[[1, 3]] + pos[[2, 4]]) / 2, "contact_normal": np.array([[1.0, 0, 0], [0, 1.0, 0]]),
         "contact_fn": np.array([5.0, 7.0]), "contact_fs": np.array([[0, 1.0, 0], [-2.0, 0, 0]]),
         "contact_branch": np.array([[3.0, 0, 0], [-1.5, 2.0, 0]]),
         "wall_id": np.array([20, 21]), "wall_pos": np.array([[-2.0, 0, 0], [5.0, 0, 0]]),
         "wall_normal": np.array([[1.0, 0, 0], [-1.0, 0, 0]]), "wall_force": np.array([[-4.0, 0, 0], [4.0, 0, 0]]),
         "wall_contact_particle": np.zeros(0, int), "wall_contact_point": np.zeros((0, 3)),
         "wall_contact_force": np.zeros((0, 3)), "wall_contact_branch": np.zeros((0, 3))}
    d["contact_sphere_branch"] = pos[[2, 4]] - pos[[1, 3]]
    assert set(d) == set(snapshot.FIELDS)  # every field of the schema
    return d


@pytest.fixture
def run(tmp_path):
    folder = tmp_path / "run"
    folder.mkdir()
    np.savez(folder / "snap_000.npz", **make_snapshot(np.zeros(3), 0.0, 0.0))
    np.savez(folder / "snap_001.npz", **make_snapshot(np.array([0.1, -0.2, 0]), np.pi / 2, 0.5))
    return folder


def test_the_files_read_back_equal_the_snapshots(run):
    res = vtk_files.export_run(run)
    assert [p.name for p in res["spheres"]] == ["spheres_000.vtu", "spheres_001.vtu", "spheres.pvd"]
    d0, d1 = (snapshot.load(run / f"snap_00{k}.npz") for k in (0, 1))
    sp = meshio.read(run / "vtk" / "spheres_001.vtu")
    assert np.allclose(sp.points, d1["sphere_pos"]) and len(sp.points) == 5
    assert np.array_equal(sp.point_data["clump_id"], [10, 10, 11, 11, 4])
    assert np.allclose(sp.point_data["radius"], d1["sphere_radius"])
    assert np.allclose(sp.point_data["displacement"], d1["sphere_pos"] - d0["sphere_pos"])
    # sphere 0 of clump 10 (v = (1, 0, 0), omega = 3 e_z), arm (0, -0.5, 0) after a quarter turn
    assert np.allclose(sp.point_data["velocity"][0], [1.0 + 1.5, 0, 0])
    assert np.allclose(sp.point_data["velocity"][4], [0, 0, 0])  # a free sphere at its own centre
    pa = meshio.read(run / "vtk" / "particles_001.vtu")
    assert np.allclose(pa.points, d1["particle_pos"])
    assert np.allclose(pa.point_data["axis_1"], [[0, 1, 0]] * 3) and np.allclose(pa.point_data["axis_2"], [[-1, 0, 0]] * 3)
    assert np.allclose(pa.point_data["displacement"], [[0.1, -0.2, 0]] * 3)
    co = meshio.read(run / "vtk" / "contacts_001.vtu")
    lines = co.cells_dict["line"]
    assert lines.shape == (2, 2)
    assert np.allclose(co.points[lines[1]], d1["sphere_pos"][[3, 4]])
    assert np.allclose(co.cell_data["fn"][0], [5.0, 7.0])
    assert np.allclose(co.cell_data["force"][0], [[5.0, 1.0, 0], [-2.0, 7.0, 0]])
    wa = meshio.read(run / "vtk" / "walls_000.vtu")
    quads = wa.cells_dict["quad"]
    assert quads.shape == (2, 4) and np.allclose(wa.points[quads[1]][:, 0], 5.0)  # the plane x = 5
    # covering the spheres' box, y in [-0.6, 2.7] and z in [-0.7, 0.7], 5 % wider about its centre
    assert np.allclose(np.sort(np.unique(wa.points[quads[1]][:, 1].round(9))), 1.05 + np.array([-1, 1]) * 1.05 * 1.65)
    assert np.allclose(np.sort(np.unique(wa.points[quads[1]][:, 2].round(9))), np.array([-1, 1]) * 1.05 * 0.7)
    assert np.allclose(wa.cell_data["force"][0], d0["wall_force"])
    pvd = ET.parse(run / "vtk" / "contacts.pvd").getroot()
    assert [(float(e.get("timestep")), e.get("file")) for e in pvd.iter("DataSet")] == [
        (0.0, "contacts_000.vtu"), (0.5, "contacts_001.vtu")]


def test_a_periodic_cell_is_one_hexahedron(run):
    d = make_snapshot(np.zeros(3), 0.0, 0.0)
    d["periodic"], d["cell_hsize"] = np.array(1), np.diag([4.0, 3.0, 1.0])
    m = vtk_files.walls_mesh(d)
    assert m.cells_dict["hexahedron"].shape == (1, 8) and np.allclose(m.points.max(axis=0), [4, 3, 1])


def test_the_script_names_a_folder_without_snapshots(tmp_path):
    res = subprocess.run([REPO / "scripts" / "export-vtk", tmp_path], capture_output=True, text=True)
    assert res.returncode == 2 and "no snapshots (snap_XXX.npz)" in res.stderr


def test_a_schema_1_snapshot_reads_as_walled_and_a_schema_2_one_needs_its_cell(tmp_path):
    """Schema 1 came before periodic cells: it reads as a walled scene's; schema 2 must say."""
    d = make_snapshot(np.zeros(3), 0.0, 0.0)
    old = {k: v for k, v in d.items() if k not in ("periodic", "cell_hsize")}
    np.savez(tmp_path / "old.npz", **{**old, "schema": np.array(1)})
    got = snapshot.load(tmp_path / "old.npz")
    assert int(got["periodic"]) == 0 and np.array_equal(got["cell_hsize"], np.zeros((3, 3)))
    np.savez(tmp_path / "new.npz", **{**old, "schema": np.array(2)})
    with pytest.raises(snapshot.SnapshotError, match="field periodic is missing"):
        snapshot.load(tmp_path / "new.npz")
    np.savez(tmp_path / "bad.npz", **{**d, "cell_hsize": np.zeros((3, 2))})
    with pytest.raises(snapshot.SnapshotError, match="cell_hsize has shape"):
        snapshot.load(tmp_path / "bad.npz")
