"""A 2D particle turns in the plane with its polar moment whatever YADE's body frame, and the time
step comes from its free degrees of freedom (yade_cases/planar_inertia_check.py)."""
import numpy as np
import pytest

pytestmark = pytest.mark.yade


@pytest.fixture(scope="module")
def check(run_yade_once):
    return run_yade_once("yade_cases/planar_inertia_check.py", timeout=600)


@pytest.mark.parametrize("grain", ["circular", "elongated2", "rhombus"])
def test_a_torque_about_z_spins_a_grain_at_the_closed_form(check, grain):
    # k steps of torque T, no damping, no contact: omega = k dt T / J, J the template's polar moment
    np.testing.assert_allclose(check[grain]["spin"]["spin_over_closed_form"], 1.0, rtol=1e-12)


def test_before_two_sphere_clumps_spun_twice_as_fast_where_yade_frame_left_the_plane(check):
    # the inertia read in YADE's body frame: a grain whose frame has no z axis on the normal got J/2
    before = check["elongated2"]["before"]
    assert before["frames_off_the_normal"] >= 6
    ratios = np.array(before["spin_over_closed_form"])
    assert np.sum(np.isclose(ratios, 2.0, rtol=1e-9)) == before["frames_off_the_normal"]
    assert np.all(np.isclose(ratios, 1.0, rtol=1e-9) | np.isclose(ratios, 2.0, rtol=1e-9))
    for grain in ("circular", "rhombus"):  # one sphere, or four off one line: the frame's z is the normal
        assert check[grain]["before"]["frames_off_the_normal"] == 0
        np.testing.assert_allclose(check[grain]["before"]["spin_over_closed_form"], 1.0, rtol=1e-12)


@pytest.mark.parametrize("grain", ["circular", "elongated2", "rhombus"])
def test_the_step_is_the_free_degrees_of_freedom_one(check, grain):
    s = check[grain]["step"]
    assert s["contacts"] > 10
    assert s["dt"] == pytest.approx(min(s["free_dof_dt"], s["rotation_cap"]), rel=1e-12)


def test_the_lamina_tilts_would_have_set_the_two_sphere_clumps_step(check):
    s = check["elongated2"]["step"]
    assert s["lamina_tilt_dt"] < 0.97 * s["free_dof_dt"]


@pytest.mark.parametrize("grain", ["circular", "elongated2", "rhombus"])
def test_the_tilt_moments_are_never_integrated(check, grain):
    assert check[grain]["max_spin"] > 100  # the grains turn: rotation is under test
    assert check[grain]["tilts_equal"]  # positions and spins bit for bit with J/2 or J about the tilts


def test_yade_frame_leaves_the_normal_for_clumps_on_one_line_only(check):
    # the diagnosis of sample.planar: two equal principal moments in 3D leave YADE's frame free
    shares = check["frames"]
    assert all(shares[f"elongated{k}"] > 0.5 for k in range(1, 6))
    assert shares["circular"] == shares["rhombus"] == shares["triangular"] == 0.0
