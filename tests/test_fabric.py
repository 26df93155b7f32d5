"""Fabric and force anisotropies on constructed contact sets with known answers, and the SFF relation."""
import numpy as np
import pytest

from analysis import contacts, fabric, stress


def drawn_2d(a_c, a_n, a_t, a_l, n=200_000, theta_0=0.0, seed=0):
    """Contacts whose normals follow E(theta) and whose forces and lengths follow the module's laws,
    all with major direction theta_0 (rejection sampling, seeded)."""
    rng = np.random.default_rng(seed)
    th = rng.uniform(0, 2 * np.pi, 3 * n)
    keep = rng.uniform(0, 1 + abs(a_c), 3 * n) < 1 + a_c * np.cos(2 * (th - theta_0))
    th = th[keep][:n]
    nrm = np.column_stack([np.cos(th), np.sin(th), np.zeros_like(th)])
    t = np.column_stack([-np.sin(th), np.cos(th), np.zeros_like(th)])
    f0, l0 = 10.0, 1e-3
    fn = f0 * (1 + a_n * np.cos(2 * (th - theta_0)))
    ft = -f0 * a_t * np.sin(2 * (th - theta_0))
    length = l0 * (1 + a_l * np.cos(2 * (th - theta_0)))
    return {"pairs": np.column_stack([np.arange(len(th)), np.arange(len(th)) + len(th)]), "normal": nrm, "fn": fn,
            "ft": ft[:, None] * t, "branch": length[:, None] * nrm}


def lw(cs):
    return stress.love_weber(cs["fn"][:, None] * cs["normal"] + cs["ft"], cs["branch"], 1.0)


def test_isotropic_normals_have_no_deviatoric_fabric():
    cs = drawn_2d(0, 0, 0, 0, n=100_000)
    sigma = lw(cs)
    for est in (fabric.anisotropies_2d(cs, sigma), fabric.fourier_fits_2d(cs, sigma)):
        for k in ("a_c", "a_n", "a_t", "a_l"):
            assert abs(est[k]) < 0.02  # sampling noise ~ 2 / sqrt(n)


@pytest.mark.parametrize("theta_0", [0.0, 0.7])
def test_known_anisotropies_are_recovered_by_both_estimators(theta_0):
    known = {"a_c": 0.3, "a_n": 0.4, "a_t": 0.1, "a_l": 0.05}
    cs = drawn_2d(*known.values(), theta_0=theta_0)
    sigma = lw(cs)
    tensor, fit = fabric.anisotropies_2d(cs, sigma), fabric.fourier_fits_2d(cs, sigma)
    for k, v in known.items():
        # statistical tolerance: a few standard errors of 200 000 contacts (~0.005), plus the
        # binning bias of the histogram fit (18 bins: sinc(pi/18) ~ 0.5 %)
        assert tensor[k] == pytest.approx(v, abs=0.01), k
        assert fit[k] == pytest.approx(v, abs=0.01), k
        assert tensor[f"{k}_signed"] == pytest.approx(v, abs=0.01)
    assert tensor["theta_c"] % np.pi == pytest.approx(theta_0, abs=0.02)
    assert fit["r2_c"] > 0.95 and fit["r2_n"] > 0.99 and fit["r2_t"] > 0.95
    assert tensor["f0"] == pytest.approx(10.0, rel=0.01) and fit["f0"] == pytest.approx(10.0, rel=0.01)


def test_sff_exact_form_matches_the_stress_of_the_constructed_set():
    known = (0.3, 0.4, 0.1, 0.05)
    cs = drawn_2d(*known)
    sigma = lw(cs)
    p, q = stress.p_q(sigma, dim=2)
    pred = fabric.sff_2d(fabric.anisotropies_2d(cs, sigma))
    assert pred["sff_exact"] == pytest.approx(q / p, rel=0.02)
    assert pred["sff_first_order"] == pytest.approx(0.4, abs=0.005)  # (a_c + a_n + a_t) / 2, sampling noise
    c, n, t, l_ = known
    exact = ((c + n + t + l_) / 2 + c * l_ * (3 * n + t) / 8) / (1 + (c * n + c * l_ + n * l_) / 2)
    assert q / p == pytest.approx(exact, rel=0.02)  # the closed form on the known values


def test_3d_axisymmetric_fabric_and_sff():
    """Normals from E(n) = (1 + a_ij n_i n_j) / 4 pi with a = a_c diag(2/3, -1/3, -1/3), i.e.
    1 + a_c (n_x^2 - 1/3), drawn by rejection; normal forces f0 (1 + a_n (n_x^2 - 1/3))."""
    rng = np.random.default_rng(1)
    v = rng.normal(size=(600_000, 3))
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    a_c, a_n = 0.4, 0.3
    keep = rng.uniform(0, 1 + 2 * a_c / 3, len(v)) < 1 + a_c * (v[:, 0] ** 2 - 1 / 3)
    n = v[keep][:200_000]
    fn = 5.0 * (1 + a_n * (n[:, 0] ** 2 - 1 / 3))
    cs = {"pairs": np.zeros((len(n), 2), int), "normal": n, "fn": fn, "ft": np.zeros_like(n), "branch": 1e-3 * n}
    sigma = lw(cs)
    est = fabric.anisotropies_3d(cs, sigma)
    assert est["a_c_signed"] == pytest.approx(a_c, abs=0.02)  # a few standard errors of 200 000 normals
    assert est["a_n_signed"] == pytest.approx(a_n, abs=0.02)
    assert abs(est["a_t_signed"]) < 1e-12
    p, q = stress.p_q(sigma, dim=3)
    assert fabric.sff_3d(est)["sff_first_order"] == pytest.approx(q / p, rel=0.05)  # first order in a


def test_merged_and_per_member_agree_where_no_pair_touches_twice():
    cs = drawn_2d(0.2, 0.1, 0.05, 0.0, n=2000)
    m = contacts.merged(cs)
    assert np.all(m["multiplicity"] == 1) and len(m["fn"]) == 2000
    order = np.argsort(cs["pairs"][:, 0])
    np.testing.assert_allclose(m["fn"], cs["fn"][order], rtol=1e-12)
    np.testing.assert_allclose(lw(m), lw(cs), rtol=1e-12, atol=1e-15)


def test_two_contacts_of_one_pair_merge_into_one():
    cs = {"pairs": np.array([[1, 2], [2, 1], [1, 3]]), "normal": np.array([[1.0, 0, 0], [-1.0, 0, 0], [0, 1.0, 0]]),
          "fn": np.array([2.0, 1.0, 4.0]), "ft": np.array([[0, 0.5, 0], [0, 0.25, 0], [0.0, 0, 0]]),
          "branch": np.array([[1e-3, 0, 0], [-1e-3, 0, 0], [0, 1e-3, 0]])}
    m = contacts.merged(cs)
    assert m["pairs"].tolist() == [[1, 2], [1, 3]] and m["multiplicity"].tolist() == [2, 1]
    assert m["fn"][0] == pytest.approx(3.0) and np.allclose(m["ft"][0], [0, 0.25, 0])  # 0.5 - 0.25 (flipped)
    np.testing.assert_allclose(lw(m), lw(cs), rtol=1e-12)  # merging keeps the stress


def test_coordination_rattlers_and_chains_of_a_constructed_network():
    # a straight chain 0-1-2-3 under strong forces, a triangle 4-5-6 (weak), particle 7 alone
    pairs = np.array([[0, 1], [1, 2], [2, 3], [4, 5], [5, 6], [4, 6]])
    br = np.array([[1, 0, 0], [1, 0, 0], [1, 0.1, 0], [1, 0, 0], [-0.5, 0.8, 0], [0.5, 0.8, 0]], float) * 1e-3
    cs = {"pairs": pairs, "normal": br / np.linalg.norm(br, axis=1, keepdims=True), "branch": br,
          "fn": np.array([10.0, 10, 10, 1, 1, 1]), "ft": np.zeros((6, 3))}
    ids = np.arange(8)
    z = contacts.coordination(cs, ids, dim=2)
    assert z["z"] == pytest.approx(12 / 8)
    # every particle has fewer than 3 partners: all are rattlers in 2D without friction
    assert z["rattler_fraction"] == 1.0
    # with friction two partners can hold a particle: the chain peels from its ends (0, 3, then 1, 2),
    # 7 is alone, the triangle stays
    zf = contacts.coordination(cs, ids, dim=2, frictional=True)
    assert zf["rattler_fraction"] == 5 / 8 and zf["z_no_rattlers"] == pytest.approx(6 / 3)
    assert contacts.rattlers(cs, ids, dim=2, frictional=True).tolist() == [True] * 4 + [False] * 3 + [True]
    assert z["z_mechanical"] == pytest.approx((12 - 2) / (8 - 1 - 2))
    ch = contacts.force_chains(cs)
    assert ch["n_chains"] == 1 and ch["max_particles"] == 4 and ch["particle_fraction"] == 1.0
    assert contacts.sliding_fraction({**cs, "ft": np.array([[0, 5.0, 0]] * 3 + [[0, 0.1, 0]] * 3)}, mu=0.5) == 0.5


def test_rattlers_are_peeled_in_cascade():
    # K4 on 0-3 (three partners each: the 2D core), 4 touches 0 and 1, 5 touches 4, 6 touches 4, 5 and 0:
    # 4 (two partners) goes first, then 5 and 6 lose theirs; the core stays
    pairs = np.array([[0, 1], [0, 2], [0, 3], [1, 2], [1, 3], [2, 3], [4, 0], [4, 1], [5, 4], [6, 4], [6, 5], [6, 0]])
    cs = {"pairs": pairs, "fn": np.ones(len(pairs))}
    r = contacts.rattlers(cs, np.arange(7), dim=2)
    assert r.tolist() == [False] * 4 + [True] * 3
    assert contacts.rattlers({**cs, "fn": np.r_[np.ones(6), np.zeros(6)]}, np.arange(7), dim=2)[4:].all()
    # in 3D every particle needs four partners: K4 alone is not enough
    assert contacts.rattlers(cs, np.arange(7), dim=3).all()


@pytest.mark.parametrize("aspect", [1.0, 0.5])
def test_branch_length_anisotropy_of_aligned_elongated_particles(aspect):
    """A rectangular packing of aligned elongated particles (centres 2 apart along x, 2 x aspect
    along y, every particle touching its four neighbours): the normals are isotropic (a_c = 0), the
    branches along x are 2 and along y 2 x aspect long, so <l n n> = diag(1, aspect) and
    a_l = 2 (1 - aspect) / (1 + aspect): 2/3 at aspect 0.5, 0 for discs. Rotating every particle's
    long axis at random (below) brings a_l back to 0: a sheared sample's a_l near 0 says its
    particles are not aligned, not that the estimator misses the lengths."""
    nx, ny = 40, 40
    x, y = np.meshgrid(np.arange(nx) * 2.0, np.arange(ny) * 2.0 * aspect, indexing="ij")
    ids = np.arange(nx * ny).reshape(nx, ny)
    pairs = np.vstack([np.column_stack([ids[:-1].ravel(), ids[1:].ravel()]),
                       np.column_stack([ids[:, :-1].ravel(), ids[:, 1:].ravel()])])
    pos = np.column_stack([x.ravel(), y.ravel(), np.zeros(nx * ny)])
    branch = pos[pairs[:, 1]] - pos[pairs[:, 0]]
    normal = branch / np.linalg.norm(branch, axis=1, keepdims=True)
    cs = {"pairs": pairs, "normal": normal, "fn": np.ones(len(pairs)), "ft": np.zeros((len(pairs), 3)), "branch": branch}
    got = fabric.anisotropies_2d(cs, np.diag([2.0, 1.0, 0.0]))
    assert abs(got["a_c"]) < 0.03  # the lattice's edge rows: (nx - 1) ny against nx (ny - 1) contacts
    assert got["a_l"] == pytest.approx(2 * (1 - aspect) / (1 + aspect), abs=0.02)
    # the same contacts with each pair's branch turned by a random multiple of 90 degrees
    # (particles whose long axes point anywhere): the lengths no longer follow the normals
    rng = np.random.default_rng(3)
    turn = rng.integers(0, 2, len(pairs)).astype(bool)
    mixed = normal.copy()
    mixed[turn] = normal[turn][:, [1, 0, 2]]
    cs_mixed = {**cs, "normal": mixed, "branch": np.linalg.norm(branch, axis=1)[:, None] * mixed}
    assert abs(fabric.anisotropies_2d(cs_mixed, np.diag([2.0, 1.0, 0.0]))["a_l"]) < 0.05


def test_3d_sff_in_tensor_form_holds_when_fabric_and_force_axes_differ():
    """Fabric major axis along x, normal-force major axis 60 degrees away in the x-y plane, tangential
    forces along the normals' tangent: for equal branch lengths the tensor form
    dev(sigma)/p = 2/5 (a^c + a^n + 3/2 a^t) is the Love-Weber stress itself (to rounding), while
    the sum of the signed magnitudes overstates q/p."""
    rng = np.random.default_rng(2)
    v = rng.normal(size=(300_000, 3))
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    keep = rng.uniform(0, 1.3, len(v)) < 1 + 0.45 * (v[:, 0] ** 2 - 1 / 3)
    n = v[keep][:100_000]
    e = np.array([np.cos(np.pi / 3), np.sin(np.pi / 3), 0.0])
    fn = 5.0 * (1 + 0.5 * ((n @ e) ** 2 - 1 / 3))
    tangent = np.cross(n, [0.0, 0.0, 1.0])
    ft = 0.3 * (n @ e)[:, None] * tangent
    cs = {"pairs": np.zeros((len(n), 2), int), "normal": n, "fn": fn, "ft": ft, "branch": 1e-3 * n}
    sigma = lw(cs)
    est = fabric.anisotropies_3d(cs, sigma)
    p, q = stress.p_q(sigma, dim=3)
    pred = fabric.sff_3d(est)
    assert pred["sff_first_order"] == pytest.approx(q / p, rel=1e-9)
    assert pred["sff_exact"] == pytest.approx(q / p, rel=1e-9)  # A_l = 0 for equal lengths
    summed = 0.4 * (est["a_c_signed"] + est["a_n_signed"] + 1.5 * est["a_t_signed"])
    assert summed > 1.1 * q / p
