"""Local strain, rotations and shear bands from constructed displacement fields with known answers."""
import math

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
    band = localisation.shear_band(x0, localisation.deviatoric_strain(g), dim=2)  # the former keys
    assert band["band"] and band["inclination_deg"] == pytest.approx(30.0, abs=2.0)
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


def jittered(n, dim, rng):
    """A loose lattice of unit spacing (one particle diameter), each point moved by up to 0.3."""
    axes = np.meshgrid(*[np.arange(n)] * dim, indexing="ij")
    x = np.column_stack([a.ravel() for a in axes] + [np.zeros(n ** dim)] * (3 - dim)).astype(float)
    x[:, :dim] += rng.uniform(-0.3, 0.3, (len(x), dim))
    return x


def banded_2d(angle_deg, thickness=6.0, slip=0.3, noise=0.02, n=60, seed=1):
    """Slip ``slip`` across a band of ``thickness`` through the centre at ``angle_deg`` from +x
    (uniform shear strain slip / thickness inside, none outside), plus displacement noise."""
    rng = np.random.default_rng(seed)
    x0 = jittered(n, 2, rng)
    t = math.radians(angle_deg)
    s = (x0[:, :2] - x0[:, :2].mean(axis=0)) @ np.array([-math.sin(t), math.cos(t)])
    x1 = x0.copy()
    x1[:, :2] += slip * np.clip(s / thickness + 0.5, 0, 1)[:, None] * np.array([math.cos(t), math.sin(t)])
    x1[:, :2] += rng.normal(0, noise, (len(x0), 2))
    return x0, x1


RADIUS = 2.5  # neighbourhood radius, in particle diameters


def strain_of(x0, x1, dim):
    return localisation.deviatoric_strain(localisation.displacement_gradient(x0, x1, RADIUS, dim))


@pytest.mark.parametrize("angle", [55.0, 125.0])  # a band and its mirror image
def test_a_constructed_2d_band_gives_its_angle_and_thickness_within_their_intervals(angle):
    x0, x1 = banded_2d(angle)
    b = localisation.detect_band(x0, strain_of(x0, x1, 2), 2, RADIUS, n_perm=199, n_boot=60)
    assert b["band"] and b["reason"] == "band" and b["p_value"] <= 0.01 and b["contrast"] > 3
    assert b["direction_deg"] == pytest.approx(angle, abs=1.0)  # tolerance: 1 degree
    assert b["inclination_deg"] == pytest.approx(55.0, abs=1.0)  # from the horizontal either way
    assert b["inclination_ci"][0] <= 55.0 <= b["inclination_ci"][1]
    assert b["direction_ci"][0] <= angle <= b["direction_ci"][1]
    assert b["thickness"] == pytest.approx(6.0, rel=0.1)  # tolerance: 10 %
    assert b["thickness_ci"][0] <= 6.0 <= b["thickness_ci"][1]
    assert b["thickness_ci"][1] - b["thickness_ci"][0] < 1.5 and b["inclination_ci"][1] - b["inclination_ci"][0] < 3
    assert b["band_fraction"] == pytest.approx(6 * 60 * math.sqrt(2) / 3600, rel=0.4)  # about the band's area share


def test_a_homogeneous_field_has_no_band():
    rng = np.random.default_rng(3)
    x0 = jittered(60, 2, rng)
    x1 = x0.copy()
    x1[:, 0] += 0.02 * x0[:, 0]  # pure shear, 2 % (deviatoric strain 0.02)
    x1[:, 1] -= 0.02 * x0[:, 1]
    x1[:, :2] += rng.normal(0, 0.02, (len(x0), 2))
    e = strain_of(x0, x1, 2)
    b = localisation.detect_band(x0, e, 2, RADIUS, n_perm=199)
    assert not b["band"] and b["reason"].startswith("no band") and b["p_value"] > 0.01
    assert math.isnan(b["inclination_deg"]) and math.isnan(b["thickness"])
    assert np.nanmean(e) == pytest.approx(0.02, rel=0.2)  # the field is strained: it is the band that is missing


def test_a_constructed_3d_band_gives_its_dip():
    rng = np.random.default_rng(5)
    x0 = jittered(18, 3, rng)
    dip = math.radians(30.0)
    normal = np.array([math.sin(dip), 0.0, math.cos(dip)])  # a plane dipping 30 degrees towards x
    along = np.array([math.cos(dip), 0.0, -math.sin(dip)])
    s = (x0 - x0.mean(axis=0)) @ normal
    x1 = x0 + 0.3 * np.clip(s / 5.0 + 0.5, 0, 1)[:, None] * along + rng.normal(0, 0.01, x0.shape)
    b = localisation.detect_band(x0, strain_of(x0, x1, 3), 3, RADIUS, axial=2, n_perm=99, n_boot=30)
    assert b["band"] and b["inclination_deg"] == pytest.approx(30.0, abs=2.0)
    assert b["inclination_ci"][0] <= 30.0 <= b["inclination_ci"][1]
    assert b["thickness"] == pytest.approx(5.0, rel=0.15)
    assert abs(np.dot(b["normal"], normal)) > 0.99


def test_band_profile_integrates_to_its_thickness_and_the_kernel_of_the_fit():
    s = np.linspace(-40, 40, 80001)
    h = localisation.band_profile(s, 1.0, 6.0, 1.2)
    assert np.sum(h) * (s[1] - s[0]) == pytest.approx(6.0, rel=1e-6)  # the smoothing keeps the integral
    assert h[np.argmin(np.abs(s - 1.0))] == pytest.approx(math.erf(3.0 / (math.sqrt(2) * 1.2)))  # mid-plane
    assert localisation.kernel_sd(3.0, 2) == pytest.approx(3 / math.sqrt(6)) and localisation.kernel_sd(3.0, 3) == pytest.approx(3 / math.sqrt(7))


def test_the_orientations_of_the_two_bounds():
    assert localisation.mohr_coulomb_deg(30.0) == 60.0 and localisation.roscoe_deg(10.0) == 50.0
    np.testing.assert_allclose(localisation.mohr_coulomb_deg(np.array([20.0, 40.0])), [55.0, 65.0])


def test_interior_leaves_out_the_particles_near_the_boundary():
    x = jittered(20, 2, np.random.default_rng(0))[:, :2]
    inside = localisation.interior(x, 2.5)
    assert inside.any() and not inside[(x < 2.0).any(axis=1) | (x > 17.0).any(axis=1)].any()


PARAMS = {"dim": 2, "d50": 1.0, "kind": "biaxial", "scene": "periodic_biaxial", "shape": "seed2_rhombus",
          "confining_stress_pa": 1.6e6, "seed": 1}


def test_the_figure_draws_a_constructed_band_beside_the_two_orientations(monkeypatch):
    from analysis import fig_localisation
    x0, x1 = banded_2d(55.0)
    e = strain_of(x0, x1, 2)
    band = localisation.detect_band(x0, e, 2, RADIUS, n_perm=99, n_boot=20)
    data = {"x": x0, "strain": e, "rotation": np.zeros(len(x0)), "from": "snap_002.npz", "to": "snap_010.npz",
            "strain_from": 0.03, "strain_to": 0.3, "dim": 2, "d50": 1.0, "axial": 1}
    monkeypatch.setattr(fig_localisation, "band_of_run", lambda r: (band, data))
    runs = [{"name": "banded", "params": PARAMS, "summary": {"peak_friction_deg": 30.0, "dilation_deg": 10.0}}]
    fig, rows = fig_localisation.build(runs)
    (row,) = rows  # one run: no seeds' mean
    assert row["band"] and row["inclination_deg"] == pytest.approx(55.0, abs=1.0)
    assert row["inclination_low"] <= row["inclination_deg"] <= row["inclination_high"]
    assert row["thickness_over_d50"] == pytest.approx(6.0, rel=0.1)
    assert row["mohr_coulomb_deg"] == 60.0 and row["roscoe_deg"] == 50.0
    assert fig_localisation.peak_snapshot(np.array([0.0, 0.015, 0.03, 0.045]), 0.029) == 2


def test_a_cell_s_band_over_its_seeds_takes_the_t_interval_of_the_runs_that_localised():
    """Bands at 60, 64 and 68 degrees, 6, 8 and 10 thick, and a run without a band: the mean of the
    three (64, sd 4, t(2) 4.303: +-9.94), the no-band run left out; Mohr-Coulomb at 65, 66, 64 gives
    the paired differences -5, -2, +4: mean -1, sd sqrt(21)."""
    got = localisation.across_seeds([60.0, 64.0, math.nan, 68.0], [6.0, 8.0, math.nan, 10.0],
                                    [65.0, 66.0, 70.0, 64.0], [50.0, 50.0, 50.0, 50.0])
    assert (got["runs"], got["bands"]) == (4, 3)
    assert got["inclination_deg"]["mean"] == pytest.approx(64.0) and got["inclination_deg"]["n"] == 3
    assert got["inclination_deg"]["half_width"] == pytest.approx(4.3027 * 4.0 / math.sqrt(3), rel=1e-4)
    assert got["thickness"]["mean"] == pytest.approx(8.0) and got["mohr_coulomb_deg"] == pytest.approx(65.0)
    assert got["minus_mohr_coulomb"]["mean"] == pytest.approx(-1.0)
    assert got["minus_mohr_coulomb"]["sd"] == pytest.approx(math.sqrt(21.0))
    assert got["minus_roscoe"]["mean"] == pytest.approx(14.0) and got["minus_roscoe"]["sd"] == pytest.approx(4.0)
    with pytest.raises(ValueError, match="different shapes"):
        localisation.across_seeds([60.0], [6.0, 8.0], [65.0], [50.0])


def test_the_figure_adds_the_seeds_mean_band_of_a_cell(monkeypatch):
    from analysis import fig_localisation
    bands = {1: {"band": True, "inclination_deg": 60.0, "inclination_ci": [55.0, 65.0], "thickness": 6.0,
                 "thickness_ci": [5.0, 7.0], "normal": [0.0, 1.0], "centre": [0.005, 0.005]},
             2: {"band": True, "inclination_deg": 66.0, "inclination_ci": [60.0, 70.0], "thickness": 8.0,
                 "thickness_ci": [7.0, 9.0], "normal": [0.0, 1.0], "centre": [0.005, 0.005]},
             3: {"band": False, "reason": "no band"}}
    x = grid(10)
    data = {"x": x, "strain": np.ones(len(x)), "rotation": np.zeros(len(x)), "from": "snap_002.npz",
            "to": "snap_010.npz", "strain_from": 0.03, "strain_to": 0.3, "dim": 2, "d50": 1.0, "axial": 1}
    monkeypatch.setattr(fig_localisation, "band_of_run", lambda r: (bands[r["params"]["seed"]], data))
    runs = [{"name": f"s{k}", "params": {**PARAMS, "seed": k},
             "summary": {"peak_friction_deg": 40.0, "dilation_deg": 16.0, "n_particles": 2000}} for k in (1, 2, 3)]
    fig, rows = fig_localisation.build(runs)
    assert [r["run"] for r in rows] == ["s1", "s2", "s3", "seeds' mean: seed2_rhombus 1600 kPa n2000"]
    mean = rows[-1]
    assert mean["inclination_deg"] == pytest.approx(63.0) and mean["thickness_over_d50"] == pytest.approx(7.0)
    hw = 12.706 * math.sqrt(18.0) / math.sqrt(2)  # two bands, sd sqrt(18), t(1)
    assert mean["inclination_high"] - mean["inclination_deg"] == pytest.approx(hw, rel=1e-3)
    assert mean["minus_mohr_coulomb_deg"] == pytest.approx(-2.0) and mean["minus_roscoe_deg"] == pytest.approx(10.0)
    assert "2 bands of 3 runs" in mean["reason"] and rows[0]["minus_mohr_coulomb_deg"] == pytest.approx(-5.0)
    bands[2] = {"band": False, "reason": "no band"}  # one band: a value, no interval
    assert fig_localisation.build(runs)[1][-1]["reason"] == "1 band of 3 runs, inclination 60.0 deg, 6.0 d50 (no interval)"
    bands[1] = {"band": False, "reason": "no band"}
    assert fig_localisation.build(runs)[1][-1]["reason"] == "no band in 3 runs"
