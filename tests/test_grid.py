"""The headline grid (studies/grid.py): each cell of a paper-scale table with the best evidence, on
constructed tables and run folders whose answers are known."""
import json

import pytest

from shapes import records
from studies import grid

DISCS = "'results/clumps/library_2d/seed2_circular.npz'"


def run(folder, shape="seed2_circular", stress=1.6e6, scene="biaxial", n=800, inertial=2e-4, seed=1,
        peak=25.0, critical=None, end=17.0):
    folder.mkdir(parents=True)
    records.write_json(folder / "params.json", {"scene": scene, "kind": "biaxial", "confining_stress_pa": stress,
                                                "shape": shape, "seed": seed, "inertial": inertial, "dim": 2})
    records.write_csv(folder / "history.csv", [{"x": 0.0, "stress_ratio": 0.0}])
    records.write_json(folder / "summary.json", {
        "status": "done", "n_particles": n, "peak_friction_deg": peak, "end_friction_deg": end,
        "critical_reached": critical is not None, "critical_friction_deg": critical if critical is not None else end})


@pytest.fixture
def world(tmp_path):
    tables = tmp_path / "tables"
    tables.mkdir()
    (tables / "paper.table").write_text(
        "# a comment line\ndescription templates sigma3 n seed inertial\n"
        f"c100_s1 {DISCS} 1e5 2000 1 2e-4\nc100_s2 {DISCS} 1e5 2000 2 2e-4\n"
        f"c1600_s1 {DISCS} 1.6e6 2000 1 2e-4\nc1600_s2 {DISCS} 1.6e6 2000 2 2e-4\n")
    studies = tmp_path / "studies"
    # size series: 3 seeds at 800 (all met the criterion), 3 at 1600 (one met it), 2 at 3200
    for n, crits in ((800, (16.0, 17.0, 18.0)), (1600, (17.5, None, None)), (3200, (None, None))):
        for s, c in enumerate(crits, 1):
            run(studies / "size" / "runs" / f"n{n}_s{s}", n=n, seed=s, peak=25.0 + n / 1600, critical=c)
    for s in (1, 2, 3):  # another rate (not this cell's), another stress (no cell of the table), a periodic cell
        run(studies / "rate" / "runs" / f"s{s}", n=6400, seed=s, inertial=1e-4, peak=40.0)
        run(studies / "other" / "runs" / f"s{s}", n=6400, seed=s, stress=8e5, peak=40.0)
        run(studies / "cell" / "runs" / f"s{s}", n=800, seed=s, scene="periodic_biaxial", peak=28.0 + s, critical=15.0)
    return tables, studies


def test_each_cell_keeps_its_largest_size_with_three_seeds_and_a_critical_interval_from_elsewhere(world):
    tables, studies = world
    rows, inputs = grid.grid({"paper": ("paper", ("biaxial", "periodic_biaxial"))}, tables, studies)
    by = {(r["stress_kpa"], r["scene"]): r for r in rows}
    assert set(by) == {(100.0, None), (1600.0, "biaxial"), (1600.0, "periodic_biaxial")}
    assert by[100.0, None]["lines"] == "3-4" and by[100.0, None]["study"] is None  # physical lines, comment counted
    walls = by[1600.0, "biaxial"]
    # 3200 has two seeds only, 6400 is at another rate or stress: 1600 is kept, its peak over 3 seeds
    assert (walls["study"], walls["particles"], walls["runs"], walls["lines"]) == ("size", "1600", 3, "5-6")
    assert walls["peak_mean"] == pytest.approx(26.0) and walls["critical_runs"] == 1
    assert walls["critical_elsewhere"]["particles"] == "800"
    assert walls["critical_elsewhere"]["critical_mean"] == pytest.approx(17.0)
    assert walls["critical_elsewhere"]["critical_half_width"] == pytest.approx(4.303 * 1.0 / 3 ** 0.5, rel=1e-3)
    cell = by[1600.0, "periodic_biaxial"]
    assert (cell["study"], cell["peak_mean"], cell["critical_runs"], cell["critical_elsewhere"]) == ("cell", 30.0, 3, None)
    assert len([p for p in inputs if p.name == "summary.json"]) == 8 + 9
    text = grid.markdown(rows, {"paper": ("paper", ())})
    assert "`yade_cases/tables/paper.table`: 1 of 2 cells with evidence." in text
    assert "| seed2_circular | 100 | - | not run here | | 0.0002 | 0 | | | | | | - | 3-4 |" in text
    assert "| 17.5 [1 of 3]; at 800 (size): 17.0 +- 2.5 [3 of 3] |" in text  # one met it at 1600: no interval


def test_a_cell_with_two_seeds_only_keeps_them_with_their_interval(world):
    tables, studies = world
    for s in (1, 2):  # the paper table's own runs, made on a cluster and collected
        run(studies / "paper" / "runs" / f"s{s}", n=2000, seed=s, stress=1e5, peak=30.0 + s)
    rows, _ = grid.grid({"paper": ("paper", ("biaxial",))}, tables, studies)
    low = next(r for r in rows if r["stress_kpa"] == 100.0)
    # two seeds only, but the only evidence there is: kept, with its interval over two
    assert (low["study"], low["runs"], low["peak_mean"]) == ("paper", 2, 31.5)
    assert low["peak_half_width"] == pytest.approx(12.706 * 0.5, rel=1e-3)


def test_the_committed_grid_is_what_the_committed_runs_give():
    """results/studies/grid.json against the collected studies (regenerate with python -m studies.grid)."""
    committed = json.loads((records.REPO / "results" / "studies" / "grid.json").read_text())
    rows, _ = grid.grid()
    assert json.loads(json.dumps(rows, default=str)) == committed["rows"]


def test_each_cell_says_which_scene_gives_its_critical_values_where_a_comparison_decided(world):
    tables, studies = world
    cell = {"shape": "seed2_circular", "confining_stress_pa": 1.6e6, "pairs": 3}
    records.write_json(studies / "cell" / "scenes.json", {"labels": ["walls", "cell"], "cells": [
        {**cell, "particles": 800, "verdict": "cell"},
        {**cell, "particles": 3200, "verdict": "neither"},  # decides nothing, though larger
        {**cell, "confining_stress_pa": 1e5, "particles": 800, "verdict": "undecided"}]})
    rows, inputs = grid.grid({"paper": ("paper", ("biaxial", "periodic_biaxial"))}, tables, studies)
    by = {(r["stress_kpa"], r["scene"]): r for r in rows}
    assert by[1600.0, "biaxial"]["critical_from"] == by[1600.0, "periodic_biaxial"]["critical_from"] == {
        "verdict": "cell", "particles": 800, "pairs": 3, "study": "cell"}
    assert by[100.0, None]["critical_from"] is None and studies / "cell" / "scenes.json" in inputs
    text = grid.markdown(rows, {"paper": ("paper", ())})
    assert "| cell ([cell](cell/scenes.md), 800, 3 pairs) | 5-6 |" in text


def test_a_row_takes_its_size_verdict_from_a_series_of_its_scene_over_several_studies(world):
    """The periodic cell at 800 in one study and at 1600 in another: the 1600 row's own study has
    one size, the series over both (analysis.size on both run folders) two, so the row names that
    series. The walled row finds no series of its scene (the cell's is another scene's): no verdict."""
    from analysis import size
    tables, studies = world
    for s in (1, 2, 3):
        run(studies / "cell2" / "runs" / f"n1600_s{s}", n=1600, seed=s, scene="periodic_biaxial", peak=28.5 + s, critical=15.2)
    assert size.main([str(studies / "cell2" / "runs"), "--out", str(studies / "cell2")]) == 0
    assert size.main([str(studies / "cell" / "runs"), str(studies / "cell2" / "runs"),
                      "--out", str(studies / "cell_series")]) == 0
    rows, inputs = grid.grid({"paper": ("paper", ("biaxial", "periodic_biaxial"))}, tables, studies)
    by = {(r["stress_kpa"], r["scene"]): r for r in rows}
    cell = by[1600.0, "periodic_biaxial"]
    assert (cell["study"], cell["particles"]) == ("cell2", "1600")
    # steps of +0.5 on the peak (sd 1 over 3 seeds at each size): not converged; the link names the series
    assert cell["size"] == "not converged ([cell_series](cell_series/size.md))"
    assert by[1600.0, "biaxial"]["size"] == ""  # no size.json of the walls' series written
    assert studies / "cell_series" / "size.json" in inputs


def test_of_two_studies_alike_in_size_and_runs_the_one_whose_runs_met_the_criterion_is_kept(world):
    """The same two samples loaded to 40 % (study 'zshort', no run critical) and on to 60 % ('long',
    one critical): 'long' is kept although 'zshort' comes later by name, which alone decided before."""
    tables, studies = world
    for s in (1, 2):
        run(studies / "zshort" / "runs" / f"s{s}", n=2000, seed=s, stress=1e5, peak=30.0, end=23.0)
        run(studies / "long" / "runs" / f"s{s}", n=2000, seed=s, stress=1e5, peak=30.0, end=22.5,
            critical=22.0 if s == 1 else None)
    rows, _ = grid.grid({"paper": ("paper", ("biaxial",))}, tables, studies)
    low = next(r for r in rows if r["stress_kpa"] == 100.0)
    assert (low["study"], low["critical_runs"], low["critical_mean"]) == ("long", 1, 22.0)


def test_a_row_shows_its_study_s_verdict_on_the_seeds_mean_curves(world):
    """The kept study's ensemble.json (analysis/ensemble.py) for the row's very cell, and nothing for another size."""
    tables, studies = world
    cell = {"scene": "periodic_biaxial", "shape": "seed2_circular", "confining_stress_pa": 1.6e6, "inertial": 2e-4,
            "reached": True, "seeds": 3, "angle": {"mean": 15.2, "half_width": 0.3}}
    records.write_json(studies / "cell" / "ensemble.json", {"cells": [{**cell, "particles": 800},
                                                                      {**cell, "particles": 1600, "reached": False}]})
    rows, inputs = grid.grid({"paper": ("paper", ("periodic_biaxial",))}, tables, studies)
    row = next(r for r in rows if r["scene"] == "periodic_biaxial")
    assert row["mean_curves"] == {"reached": True, "seeds": 3, "mean": 15.2, "half_width": 0.3}
    assert studies / "cell" / "ensemble.json" in inputs
    assert "| critical 15.2 +- 0.3 [3] |" in grid.markdown(rows, {"paper": ("paper", ())})
    assert grid.curves(None) == "-" and grid.curves({**row["mean_curves"], "reached": False}).startswith("not critical")
