"""Flat faces: detection, regions of error, the lattice rule's sagitta bound (shapes/clumps/flat.py)."""
import numpy as np
import pytest

from shapes.clumps import flat, skeleton
from shapes.clumps.skeleton import ClumpSettings
from shapes.geometry3d import solids


def _planes(solid, n=48):
    mask, h, origin = solid.grid(n)
    return flat.detect_planes(mask, h, origin), h


@pytest.mark.parametrize("half", [(0.5, 0.5, 0.5), (1.0, 0.5, 0.5)])
def test_box_has_six_faces_with_their_normals_and_offsets(half):
    planes, h = _planes(solids.box(*half))
    assert len(planes) == 6
    normals = np.array([p.normal for p in planes])
    for axis in range(3):
        for sign in (1, -1):
            k = int(np.argmax(normals @ (sign * np.eye(3)[axis])))
            assert np.degrees(np.arccos(min(1.0, normals[k] @ (sign * np.eye(3)[axis])))) < 0.5
            assert planes[k].offset == pytest.approx(half[axis], abs=h / 4)


def test_ellipsoid_has_no_flat_face():
    assert flat.detect_planes(*solids.ellipsoid(1.0, 0.6, 0.5).grid(48)) == []


def test_regions_of_known_points_on_the_unit_cube():
    planes, _ = _planes(solids.box(0.5, 0.5, 0.5))
    pts = np.array([[0, 0, 0], [0.47, 0, 0], [0.47, 0.47, 0], [0.47, 0.47, 0.47], [0.55, 0.47, 0]])
    assert flat.region_counts(pts, planes, 0.05).tolist() == [0, 1, 2, 3, 2]


@pytest.mark.parametrize("fraction", [0.05, 0.2, 0.5])
@pytest.mark.parametrize("edge", [False, True])
def test_lattice_spacing_meets_the_sagitta_bound_exactly(fraction, edge):
    r = np.array([0.1, 1.0, 3.0])
    s = flat.lattice_spacing(r, fraction, edge)
    assert np.allclose(flat.sagitta(r, s, edge), fraction * r)
    assert np.all(flat.sagitta(r, 1.01 * s, edge) > fraction * r)


def test_face_lattice_dimples_on_the_plane_are_within_the_bound():
    """Walking in from the face along its normal, the union of the lattice's balls is reached
    within ``fraction r`` everywhere (inside the lattice), exactly so at the cells' centres, and
    every ball is tangent to the face."""
    plane = flat.Plane(np.array([0.0, 0.0, 1.0]), 0.5, 1.0, 0.0)
    r, fraction = 0.1, 0.2
    c = flat.face_lattice(plane, r, fraction, 0.3, np.zeros(3))
    assert np.allclose(plane.depth(c), r)
    s = float(flat.lattice_spacing(r, fraction))
    cells = c[np.linalg.norm(c[:, :2], axis=1) < 0.1][:, :2] + s / 2  # cell centres: the deepest dimples
    xy = np.vstack([np.random.default_rng(0).uniform(-0.15, 0.15, (500, 2)), cells])
    t = np.linspace(0, 0.5 * r, 2001)
    walk = np.column_stack([np.repeat(xy, len(t), 0), np.tile(0.5 - t, len(xy))])
    hit = (skeleton.union_depth(walk, c, np.full(len(c), r)) >= 0).reshape(len(xy), len(t))
    dimple = t[np.argmax(hit, axis=1)]
    assert hit.any(axis=1).all() and dimple.max() <= fraction * r + t[1]
    assert dimple[-len(cells):] == pytest.approx(fraction * r, abs=t[1])  # the bound is met, not slack


def test_edge_row_is_tangent_to_both_faces():
    p1 = flat.Plane(np.array([1.0, 0, 0]), 0.5, 1.0, 0.0)
    p2 = flat.Plane(np.array([0, 1.0, 0]), 0.5, 1.0, 0.0)
    c = flat.edge_row(p1, p2, 0.05, 0.2, 0.4, np.zeros(3))
    assert len(c) > 5 and np.allclose(p1.depth(c), 0.05) and np.allclose(p2.depth(c), 0.05)
    assert flat.edge_row(p1, flat.Plane(-p1.normal, 0.5, 1.0, 0.0), 0.05, 0.2, 0.4, np.zeros(3)).shape == (0, 3)


def test_error_by_region_adds_up_to_one_minus_iou():
    from shapes.clumps import fidelity
    cube = solids.box(0.5, 0.5, 0.5)
    planes, _ = _planes(cube)
    c, r = np.zeros((1, 3)), np.array([0.55])
    pts, a, b, h = fidelity.iou_grid(cube, c, r)
    rows = flat.error_by_region(pts, a, b, planes, 0.06, h ** 3)
    assert sum(x["share"] for x in rows) == pytest.approx(1.0)
    assert sum(x["volume"] for x in rows) == pytest.approx(1.0)
    diff = sum(x["missing"] + x["extra"] for x in rows)
    inter = 1 - sum(x["missing"] for x in rows)
    assert inter / (1 + sum(x["extra"] for x in rows)) == pytest.approx(fidelity.iou(cube, c, r), abs=1e-9)
    assert diff > 0
    corner = rows[flat.REGIONS.index("corner")]
    assert corner["missing"] == pytest.approx(corner["volume"])  # a centred ball leaves the corners empty


def test_rule_off_is_the_plain_placement_and_on_adds_tangent_members():
    cube = solids.box(0.5, 0.5, 0.5)
    mask, h, origin = cube.grid(32)
    base = ClumpSettings(n_spheres=20, refine=False, resolution=32)
    plain = skeleton.skeleton_clump(mask, h, origin, cube.volume, cube.inertia, base)
    again = skeleton.skeleton_clump(mask, h, origin, cube.volume, cube.inertia,
                                    ClumpSettings(n_spheres=20, refine=False, resolution=32, flat_share=0.0))
    assert np.array_equal(plain["centres"], again["centres"]) and np.array_equal(plain["radii"], again["radii"])
    ruled_settings = ClumpSettings(n_spheres=20, refine=False, resolution=32, flat_share=0.5)
    ruled = skeleton.skeleton_clump(mask, h, origin, cube.volume, cube.inertia, ruled_settings)
    assert len(ruled["radii"]) == 20
    planes = flat.detect_planes(mask, h, origin)
    sizes = np.array(ruled_settings.flat_radii) * ruled_settings.r_min * cube.equivalent_radius

    def tangent_members(res):
        r = res["radii"] - res["delta"]
        of_rule = np.isclose(r[:, None], sizes[None]).any(1)
        gap = np.min(np.abs(np.stack([p.depth(res["centres"]) for p in planes], -1) - r[:, None]), axis=1)
        return of_rule & (gap < 1e-9)

    assert tangent_members(ruled).sum() == 10  # the rule's share, each tangent to a detected face
    assert tangent_members(plain).sum() == 0
