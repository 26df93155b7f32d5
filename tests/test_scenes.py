"""Walls against a periodic cell, run by run, from constructed run folders with known angles."""
import json
import math

import pytest

from analysis import intervals, runs, scenes


def run(root, name, seed, peak, crit=None, end=30.0, x_end=0.4, status="done", shape="seed2_rhombus"):
    f = root / name
    f.mkdir(parents=True)
    (f / "params.json").write_text(json.dumps({"scene": "biaxial", "kind": "biaxial", "confining_stress_pa": 1.6e6,
                                               "shape": shape, "seed": seed}))
    (f / "summary.json").write_text(json.dumps({"status": status, "peak_friction_deg": peak,
                                                "critical_reached": crit is not None,
                                                "critical_friction_deg": crit if crit is not None else float("nan"),
                                                "end_friction_deg": end, "n_particles": 800, "x_end": x_end}))
    (f / "history.csv").write_text("x,stress_ratio,eps_v\n0,0,0\n")


def load(root):
    return [runs.load(p) for p in sorted(root.iterdir())]


def test_paired_differences_and_the_critical_share_decide(tmp_path):
    walls, cell = tmp_path / "walls", tmp_path / "cell"
    for k, (pw, cw) in enumerate(((37.0, 23.0), (38.0, None), (39.0, 24.0)), 1):
        run(walls, f"r_seed{k}", k, pw, cw, x_end=0.2 if cw else 0.4)
    for k, (pc, cc) in enumerate(((40.0, 25.0), (41.5, 26.0), (42.0, 27.0)), 1):
        run(cell, f"r_seed{k}", k, pc, cc, x_end=0.15)
    run(cell, "only_in_cell", 9, 50.0, 30.0)  # no namesake among the walls: not paired
    (row,) = scenes.compare(load(walls), load(cell), ("walls", "cell"))
    assert row["pairs"] == 3 and (row["critical_runs_a"], row["critical_runs_b"]) == (2, 3)
    peak = intervals.paired_difference([40.0, 41.5, 42.0], [37.0, 38.0, 39.0])
    assert row["peak_diff"] == pytest.approx(3.1666666, abs=1e-6) == pytest.approx(peak["mean"])
    assert row["peak_diff_low"] == pytest.approx(peak["low"])
    assert row["critical_pairs"] == 2 and row["critical_diff"] == pytest.approx(2.5)  # seeds 1 and 3: 2 and 3
    assert row["critical_mean_a"] == pytest.approx(23.5) and row["critical_mean_b"] == pytest.approx(26.0)
    assert row["x_end_a"] == pytest.approx((0.2 + 0.4 + 0.2) / 3)
    assert row["verdict"] == "cell"  # three runs met the criterion in the cell, two between walls


@pytest.mark.parametrize("shift, expected", [(0.0, "walls"), (3.0, "cell")])
def test_on_a_tie_a_resolved_difference_picks_the_cell_else_the_walls(tmp_path, shift, expected):
    walls, cell = tmp_path / "walls", tmp_path / "cell"
    for k, (c, noise) in enumerate(((23.0, 0.3), (24.0, -0.2), (25.0, 0.1)), 1):
        run(walls, f"r{k}", k, 38.0, c)
        run(cell, f"r{k}", k, 40.0, c + shift + noise)
    (row,) = scenes.compare(load(walls), load(cell), ("walls", "cell"))
    assert row["verdict"] == expected
    assert (row["critical_diff_low"] > 0) == (expected == "cell")


def test_too_few_critical_pairs_decide_nothing_and_the_command_writes_its_table(tmp_path):
    walls, cell = tmp_path / "walls", tmp_path / "cell"
    run(walls, "r1", 1, 38.0, 23.0)
    run(cell, "r1", 1, 40.0, 25.0)
    run(walls, "r2", 2, 38.0, status="stopped at iteration 5: overlap")  # not finished: not paired
    run(cell, "r2", 2, 40.0, 25.0)
    (row,) = scenes.compare(load(walls), load(cell))
    assert row["pairs"] == 1 and row["verdict"] == "undecided" and math.isinf(row["critical_half_width_a"])
    assert scenes.verdict({**row, "pairs": 3}) == "neither"  # 1 of 3 in each: met by chance
    assert scenes.main([str(walls), str(cell), "--out", str(tmp_path / "out")]) == 0
    text = (tmp_path / "out" / "scenes.md").read_text()
    assert "| seed2_rhombus | 1600 | 800 | 1 | 1 / 1 |" in text and "undecided" in text
    assert json.loads((tmp_path / "out" / "scenes.json").read_text())["labels"] == ["walls", "cell"]
    assert (tmp_path / "out" / "fig_scenes.png").stat().st_size > 10_000


def analysed(folder, central_slope, window=(0.2, 0.4)):
    """Give a run folder the analysis a study summary reads: over ``window`` its central porosity
    grows by ``central_slope`` a unit strain."""
    from shapes import records
    (folder / "analysis.json").write_text(json.dumps({"window_used": list(window)}))
    records.write_csv(folder / "analysis.csv", [{"strain": x, "porosity_walls": 0.15, "porosity_central": 0.14 + central_slope * x}
                                                for x in (0.0, 0.2, 0.25, 0.3, 0.35, 0.4)])


def test_the_central_porosity_drift_is_paired_beside_the_angles(tmp_path):
    """Constructed: between walls the interior loosens by 0.08 a unit strain, in the cell by 0.01
    (+-0.002 per seed); the end windows differ by -1.5 +- 0.5. The paired differences are those of
    the constructed values; a cell with runs not analysed has no drift (NaN), not a zero."""
    walls, cell = tmp_path / "walls", tmp_path / "cell"
    for k, (noise, dend) in enumerate(((0.002, -1.0), (0.0, -1.5), (-0.002, -2.0)), 1):
        run(walls, f"r{k}", k, 38.0, end=24.5)
        run(cell, f"r{k}", k, 40.0, end=24.5 + dend)
        analysed(walls / f"r{k}", 0.08)
        analysed(cell / f"r{k}", 0.01 + noise)
    run(walls, "s1", 1, 30.0, shape="seed2_circular")
    run(cell, "s1", 1, 31.0, shape="seed2_circular")
    rows = {r["shape"]: r for r in scenes.compare(load(walls), load(cell), ("walls", "cell"))}
    row = rows["seed2_rhombus"]
    assert row["central_slope_mean_a"] == pytest.approx(0.08) and row["central_slope_mean_b"] == pytest.approx(0.01)
    drift = intervals.paired_difference([0.012, 0.01, 0.008], [0.08] * 3)
    assert row["central_slope_diff"] == pytest.approx(-0.07)
    assert (row["central_slope_diff_low"], row["central_slope_diff_high"]) == pytest.approx((drift["low"], drift["high"]))
    assert row["end_diff"] == pytest.approx(-1.5) and row["end_diff_high"] < 0
    assert math.isnan(rows["seed2_circular"]["central_slope_mean_a"]) and math.isnan(rows["seed2_circular"]["central_slope_diff"])
    assert scenes.main([str(walls), str(cell), "--out", str(tmp_path / "out")]) == 0
    text = (tmp_path / "out" / "scenes.md").read_text()
    assert f"| +0.080 / +0.010 | -0.070 [{drift['low']:+.3f}, {drift['high']:+.3f}] |" in text
    assert "| -1.5 [" in text
