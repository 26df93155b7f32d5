"""Local strain, rotations and shear bands from constructed displacement fields with known answers."""
import numpy as np
import pytest

from analysis import forces, localisation


def grid(n=40, spacing=1e-3):
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    x = np.column_stack([i.ravel(), j.ravel(), np.zeros(n * n)]) * spacing
    return x


def test_affine_simple_shear_is_recovered_exactly():
    x0 = grid()
    gamma = 0.01
    x1 = x0.copy()
    x1[:, 0] += gamma * x0[:, 1]
    g = localisation.displacement_gradient(x0, x1, 2.5e-3, dim=2)
    np.testing.assert_allclose(g[:, 0, 1], gamma, rtol=1e-9)
    np.testing.assert_allclose(localisation.deviatoric_strain(g), gamma / 2, rtol=1e-9)  # largest shear strain


def test_an_inclined_band_is_found_with_its_thickness():
    x0 = grid(60)
    angle, width = np.radians(30.0), 6e-3
    normal = np.array([-np.sin(angle), np.cos(angle)])
    s = (x0[:, :2] - 0.03) @ normal  # signed distance from a line through the centre at 30 degrees
    slip = 1e-3 * np.clip(s / width + 0.5, 0, 1)  # the material slips along the band across its width
    x1 = x0.copy()
    x1[:, :2] += slip[:, None] * np.array([np.cos(angle), np.sin(angle)])
    g = localisation.displacement_gradient(x0, x1, 1.5e-3, dim=2)
    band = localisation.shear_band(x0, localisation.deviatoric_strain(g), dim=2)
    assert band["inclination_deg"] == pytest.approx(30.0, abs=2.0)
    assert band["thickness"] == pytest.approx(width, rel=0.3)  # the fit smears the band by about one spacing


def test_rotations_from_quaternions():
    a0, a1 = np.array([0.1, -3.0]), np.array([0.4, 3.0])
    q = lambda a: np.column_stack([np.cos(a / 2), 0 * a, 0 * a, np.sin(a / 2)])  # noqa: E731
    rot = localisation.rotation_increment(q(a0), q(a1), dim=2)
    np.testing.assert_allclose(rot, [0.3, 6.0 - 2 * np.pi], atol=1e-12)  # wrapped to (-pi, pi]
    np.testing.assert_allclose(localisation.rotation_increment(q(a0), q(a1), dim=3), np.abs(rot), atol=1e-7)


def test_force_pdf_exponents_of_a_constructed_distribution():
    rng = np.random.default_rng(0)
    f = rng.exponential(1.0, 400_000)  # P(x) = exp(-x), mean 1: beta = 1
    assert forces.pdf(f, bins=50, top=6)["beta"] == pytest.approx(1.0, abs=0.05)
    f = rng.uniform(0, 1, 400_000) ** (1 / 1.5)  # P(f) ~ f^0.5 on [0, 1]: alpha = 0.5 at any scale
    assert forces.pdf(f, bins=50, top=2)["alpha"] == pytest.approx(0.5, abs=0.05)
