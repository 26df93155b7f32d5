"""Seeds for a 95 % half-width (analysis/seeds.py): the pooled sd in closed form, the t-interval's
seed count, the 1 / sqrt(N) scaling on constructed series, and the plan of the committed size series."""
import csv
import json
import math

import numpy as np
import pytest
from scipy import stats

from analysis import seeds
from shapes import records


def test_the_pooled_sd_scales_each_size_to_the_target_and_weights_it_by_its_degrees_of_freedom():
    cells = [{"particles": 400, "sd": 2.0, "n": 3}, {"particles": 1600, "sd": 1.0, "n": 3},
             {"particles": 800, "sd": math.nan, "n": 1}]  # one seed: no scatter, left out
    p = seeds.pooled_sd(cells, 1600)
    assert p["sd"] == pytest.approx(1.0) and p["dof"] == 4 and p["sizes"] == 2  # (2 * 4 * 400/1600 + 2 * 1) / 4
    assert p["sd_upper"] == pytest.approx(math.sqrt(4 / stats.chi2.ppf(0.05, 4)))  # 2.372
    assert seeds.pooled_sd(cells, 400)["sd"] == pytest.approx(2.0)
    assert math.isnan(seeds.pooled_sd(cells[2:], 1600)["sd"])


def test_the_seed_count_is_the_smallest_whose_t_interval_is_within_the_half_width():
    assert seeds.seeds_for(1.0, 1.0) == 7  # t(6) / sqrt(7) = 0.925; t(5) / sqrt(6) = 1.050
    assert seeds.seeds_for(0.2, 1.0) == 3  # t(1) 0.2 / sqrt(2) = 1.80; t(2) 0.2 / sqrt(3) = 0.50
    assert seeds.seeds_for(50.0, 1.0) is None and seeds.seeds_for(math.nan, 1.0) is None


def test_on_series_whose_scatter_falls_as_one_over_sqrt_n_the_pooled_variance_is_unbiased_at_the_target():
    rng = np.random.default_rng(7)
    sizes, k, target = (400, 800, 1600), 30.0, 2000  # sd(N) = k / sqrt(N)
    var = []
    for _ in range(3000):
        cells = [{"particles": n, "n": 3, "sd": float(np.std(rng.normal(0, k / math.sqrt(n), 3), ddof=1))} for n in sizes]
        var.append(seeds.pooled_sd(cells, target)["sd"] ** 2)
    assert np.mean(var) == pytest.approx(k ** 2 / target, rel=0.04)


def _pooled_from_size_table(series: str, shape: str, output: str, target: int, stress: float = 1.6e6) -> tuple[int, float]:
    """The dof and pooled sd at ``target`` by hand, from a series' committed size.csv (one confining stress)."""
    table = [r for r in csv.DictReader(open(records.REPO / f"results/studies/{series}/size.csv"))
             if r["shape"] == shape and r["output"] == output and int(r["seeds"]) > 1
             and float(r["confining_stress_pa"]) == stress]
    dof = sum(int(r["seeds"]) - 1 for r in table)
    return dof, math.sqrt(sum((int(r["seeds"]) - 1) * float(r["sd"]) ** 2 * int(r["particles"]) / target
                              for r in table) / dof)


def test_the_committed_size_series_plan_pools_the_sds_of_each_series_size_table(tmp_path):
    runs = [str(records.REPO / f"results/studies/{s}/runs") for s in ("size_2d", "size_3d")]
    assert seeds.main([*runs, "--at", "2000", "--out", str(tmp_path)]) == 0
    cells = {c["shape"]: c["plan"] for c in json.loads((tmp_path / "seeds_plan.json").read_text())["cells"]}
    for series, shape in (("size_2d", "seed2_rhombus"), ("size_3d", "spheres")):
        peak = next(r for r in cells[shape] if r["output"] == "peak_friction_deg")
        dof, sd = _pooled_from_size_table(series, shape, "peak_friction_deg", 2000)
        assert peak["dof"] == dof and peak["sd"] == pytest.approx(sd, rel=1e-9)
        assert peak["seeds"] == seeds.seeds_for(peak["sd"], 1.0)
    rhombus = next(r for r in cells["seed2_rhombus"] if r["output"] == "peak_friction_deg")
    assert rhombus["seeds"] > 3  # three seeds are not enough
    text = (tmp_path / "seeds_plan.md").read_text()
    assert "| seed2_rhombus | 1600 | 0.0002 | peak | 2000 |" in text and "| spheres | 1600 | 0.0002 | peak | 2000 |" in text


def test_a_series_given_twice_is_refused_before_anything_is_written(tmp_path, capsys):
    runs = str(records.REPO / "results/studies/size_2d/runs")
    assert seeds.main([runs, runs, "--at", "2000", "--out", str(tmp_path)]) == 2
    assert "give each cell's series once" in capsys.readouterr().err and not any(tmp_path.iterdir())


def test_folders_joined_by_commas_are_one_series_of_one_scene(tmp_path, capsys):
    """The periodic cell's sizes over two studies pool as the one series analysis.size made of them
    (size_2d_periodic/size.csv); a join of the walls' and the cell's folders is refused."""
    joined = ",".join(str(records.REPO / f"results/studies/{s}/runs") for s in ("walls_vs_periodic",
                                                                                 "seed2_paper_periodic_biaxial"))
    assert seeds.main([joined, "--at", "2000", "--out", str(tmp_path / "cell")]) == 0
    cells = {(c["shape"], c["confining_stress_pa"]): c["plan"]
             for c in json.loads((tmp_path / "cell" / "seeds_plan.json").read_text())["cells"]}
    peak = next(r for r in cells["seed2_circular", 1.6e6] if r["output"] == "peak_friction_deg")
    dof, sd = _pooled_from_size_table("size_2d_periodic", "seed2_circular", "peak_friction_deg", 2000)
    assert peak["dof"] == dof >= 8 and peak["sd"] == pytest.approx(sd, rel=1e-9)
    mixed = ",".join(str(records.REPO / f"results/studies/{s}/runs") for s in ("size_2d", "walls_vs_periodic"))
    assert seeds.main([mixed, "--at", "2000", "--out", str(tmp_path / "mixed")]) == 2
    assert "one scene" in capsys.readouterr().err and not (tmp_path / "mixed").exists()
