"""The critical state on the seeds' mean curves (analysis/ensemble.py), on constructed runs whose
answers are known."""
import json
import math

import numpy as np
import pytest

from analysis import ensemble, strength
from shapes import records

CRITERION = {"span": 0.2, "ratio_rate": 0.1, "volume_rate": strength.volume_rate_of(1.0, "biaxial")}


def run(seed, x, ratio, volume=None, reached=False, name=None, scene="periodic_biaxial"):
    x = np.asarray(x, float)
    return {"name": name or f"s{seed}",
            "params": {"seed": seed, "kind": "biaxial", "scene": scene, "shape": "seed2_rhombus",
                       "confining_stress_pa": 1.6e6, "inertial": 2e-4},
            "summary": {"status": "done", "n_particles": 2000, "critical_reached": reached, "critical_criterion": CRITERION},
            "history": {"x": x, "stress_ratio": np.asarray(ratio, float),
                        "volume": np.ones_like(x) if volume is None else np.asarray(volume, float)}}


def test_the_mean_curves_are_on_the_shortest_run_s_range_at_the_runs_spacing():
    a = {"x": np.linspace(0, 0.4, 41), "stress_ratio": np.linspace(0, 0.4, 41), "volume": np.ones(41)}
    b = {"x": np.linspace(0, 0.5, 26), "stress_ratio": 2 * np.linspace(0, 0.5, 26), "volume": np.linspace(1, 0.5, 26)}
    x, m, v, each = ensemble.mean_curves([a, b], "biaxial")
    assert x[0] == 0 and x[-1] == pytest.approx(0.4) and len(x) == 28  # 0.4 / 0.015 (the median spacing) = 26.7 -> 27 steps
    np.testing.assert_allclose(m, 1.5 * x, atol=1e-12)  # linear curves interpolate exactly
    np.testing.assert_allclose(v, 0.5 * (0 + x), atol=1e-12)  # volumetric strain 1 - V/V0: 0 and x
    assert len(each) == 2


def test_seeds_that_fail_alone_on_opposite_trends_meet_the_criterion_together():
    """q/p = 0.5 + c (x - 0.3) with c = +0.5, -0.5, 0: the first two fail alone (slope 0.5 > 0.1),
    their mean is flat at sin(30 deg), so the mean curves are critical over the whole test and each
    seed's angle over it is asin(0.5 - 0.1 c)."""
    x = np.linspace(0, 0.4, 201)
    cs = (0.5, -0.5, 0.0)
    cell = [run(k + 1, x, 0.5 + c * (x - 0.3), reached=(c == 0)) for k, c in enumerate(cs)]
    alone = [strength.critical_state(x, r["history"]["stress_ratio"], np.zeros_like(x), "biaxial", **CRITERION)
             for r in cell]
    assert [a["critical_reached"] for a in alone] == [False, False, True]
    got = ensemble.judge(cell)
    assert got["reached"] and got["runs_reached"] == 1 and got["seeds"] == 3
    assert got["window"] == pytest.approx([0.0, 0.4]) and got["mean_curve_friction_deg"] == pytest.approx(30.0)
    want = [math.degrees(math.asin(0.5 - 0.1 * c)) for c in cs]
    assert got["angle"]["mean"] == pytest.approx(np.mean(want)) and got["angle"]["n"] == 3
    assert got["angle"]["sd"] == pytest.approx(np.std(want, ddof=1))


def test_a_cell_still_dilating_on_its_mean_is_not_critical_and_gives_its_end_window():
    x = np.linspace(0, 0.4, 201)
    cell = [run(k, x, np.full_like(x, 0.4), volume=1 + 0.1 * x) for k in (1, 2)]  # dilating 0.1 a unit strain
    got = ensemble.judge(cell)
    assert not got["reached"] and "volume" in got["reason"] and got["window"] == pytest.approx([0.2, 0.4], abs=2e-3)
    assert got["volume_slope"] == pytest.approx(-0.1, rel=1e-6) and got["dilatancy_deg"] > 1.0


def test_one_sample_twice_and_mixed_criteria_are_refused():
    x = np.linspace(0, 0.4, 41)
    with pytest.raises(ValueError, match=r"seed\(s\) \[1\] twice"):
        ensemble.judge([run(1, x, 0.4 + 0 * x, name="a"), run(1, x, 0.4 + 0 * x, name="b")])
    other = run(2, x, 0.4 + 0 * x)
    other["summary"]["critical_criterion"] = {**CRITERION, "span": 0.05}
    with pytest.raises(ValueError, match="judged differently"):
        ensemble.judge([run(1, x, 0.4 + 0 * x), other])


def test_cells_group_by_scene_and_need_two_runs():
    x = np.linspace(0, 0.4, 41)
    rows = ensemble.cells([run(1, x, 0.4 + 0 * x), run(2, x, 0.4 + 0 * x), run(1, x, 0.4 + 0 * x, scene="biaxial")])
    assert [(r["scene"], r["seeds"]) for r in rows] == [("periodic_biaxial", 2)]
    assert "| periodic_biaxial | seed2_rhombus | 1600 | 2000 | 0.0002 | 2 | 0 | 0.400 | critical |" in ensemble.markdown(rows)


def test_main_writes_the_table_the_figure_and_refuses_one_sample_in_two_folders(tmp_path):
    x = np.linspace(0, 0.4, 81)

    def folder(root, seed, slope):
        f = root / f"s{seed}"
        f.mkdir(parents=True)
        r = run(seed, x, 0.4 + slope * (x - 0.3))
        records.write_json(f / "params.json", r["params"])
        records.write_json(f / "summary.json", r["summary"])
        records.write_csv(f / "history.csv", [{"x": a, "stress_ratio": b, "volume": 1.0}
                                              for a, b in zip(x, r["history"]["stress_ratio"])])
    for seed, slope in ((1, 0.4), (2, -0.4)):
        folder(tmp_path / "a", seed, slope)
    assert ensemble.main([str(tmp_path / "a"), "--out", str(tmp_path / "out")]) == 0
    assert "| 0.400 | critical |" in (tmp_path / "out" / "ensemble.md").read_text()
    got = json.loads((tmp_path / "out" / "ensemble.json").read_text())["cells"]
    assert got[0]["reached"] and got[0]["seeds"] == 2
    assert (tmp_path / "out" / "fig_ensemble.png").stat().st_size > 10_000
    folder(tmp_path / "b", 1, 0.0)  # seed 1 again: the same sample in another study
    assert ensemble.main([f"{tmp_path / 'a'},{tmp_path / 'b'}", "--out", str(tmp_path / "out2")]) == 2
    assert not (tmp_path / "out2").exists()


def _cell(n, mean, sd, seeds=3, reached=True, shape="seed2_rhombus"):
    return {"scene": "periodic_biaxial", "shape": shape, "confining_stress_pa": 1.6e6, "inertial": 2e-4,
            "particles": n, "reached": reached, "angle": {"mean": mean, "sd": sd, "n": seeds}}


def test_size_steps_take_welch_s_interval_and_judge_only_critical_pairs():
    """Two sizes of three seeds each, sd s on both: the change's variance is 2 s^2 / 3 with Welch's
    4 degrees of freedom (t = 2.776): s = 0.1 gives +-0.227 (within 1 degree with its interval),
    s = 0.5 gives +-1.133 (the mean change 0.5 alone within: provisional); a pair whose smaller
    size's mean curves are not critical is not judged; another shape is its own series."""
    rows = [_cell(1600, 16.0, 0.1), _cell(2000, 16.5, 0.1), _cell(1600, 23.0, 0.5, shape="seed2_triangular"),
            _cell(2000, 23.5, 0.5, shape="seed2_triangular"), _cell(3200, 23.6, 0.5, shape="seed2_triangular"),
            _cell(800, 22.0, 1.0, reached=False, shape="seed2_triangular")]
    got = ensemble.size_steps(rows)
    assert [(s["shape"], s["particles"], s["particles_next"]) for s in got] == [
        ("seed2_rhombus", 1600, 2000), ("seed2_triangular", 800, 1600), ("seed2_triangular", 1600, 2000),
        ("seed2_triangular", 2000, 3200)]
    rh, tri800, tri1600, _ = got
    assert rh["change"] == pytest.approx(0.5) and rh["half_width"] == pytest.approx(2.7764 * math.sqrt(0.02 / 3), rel=1e-4)
    assert rh["verdict"] == "within" and rh["both_critical"]
    assert tri1600["half_width"] == pytest.approx(2.7764 * math.sqrt(0.5 / 3), rel=1e-4) and tri1600["verdict"] == "provisional"
    assert tri800["verdict"] == "not judged" and not tri800["both_critical"] and tri800["change"] == pytest.approx(1.0)
    assert "| periodic_biaxial | seed2_rhombus | 1600 | 1600 -> 2000 | 0.50 +- 0.23 | critical windows | 1 | within |" \
        in ensemble.steps_markdown(got)


def test_the_figure_draws_each_row_with_its_own_cell_s_runs_whatever_the_rows_order():
    """Two cells (walls at q/p 0.3, the cell at 0.5): with the rows given in the reverse order, each
    panel's title names its row's scene and its thick mean curve is that cell's ratio."""
    x = np.linspace(0, 0.4, 41)
    loaded = [run(s, x, 0.5 + 0 * x) for s in (1, 2)] + [run(s, x, 0.3 + 0 * x, scene="biaxial") for s in (1, 2)]
    rows = ensemble.cells(loaded)
    assert [r["scene"] for r in rows] == ["biaxial", "periodic_biaxial"]
    fig = ensemble.figure(loaded, rows[::-1])
    for ax, want_scene, want_ratio in zip(fig.axes[::2], ("periodic_biaxial", "biaxial"), (0.5, 0.3)):
        assert ax.get_title().startswith(want_scene + " ")
        np.testing.assert_allclose(ax.lines[-1].get_ydata(), want_ratio)
