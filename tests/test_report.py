"""results/REPORT.md: headline numbers first, then the gallery; and no committed result names a
path of the machine that made it."""
import json
import os
import re

from analysis import report
from conftest import REPO

ABSOLUTE = re.compile(r"(?<![\w.$<>-])/(?:tmp|work|home|root|usr|opt|mnt|var|srv|scratch)/")


def test_the_headline_numbers_come_before_the_gallery(tmp_path):
    seed2 = tmp_path / "seed2_shapes"
    seed2.mkdir()
    cols = "shape,n,aspect_ratio_diff,circularity_diff,sf_diff,af_diff\n"
    (seed2 / "indexes.csv").write_text(cols + "rhombus,40,-0.002,0.009,21.86,0.58\nrhombus,80,0.001,-0.003,28.14,1.36\n")
    text = report.report(tmp_path)
    assert ("largest |difference| over the eight shapes at N = 40, 80: aspect ratio 0.002, circularity 0.009, "
            "SF 28.1 points, AF 1.4 points") in text
    real = report.report(REPO / "results")
    first_image = real.index("![")
    assert real.index("## Headline numbers") < real.index("## Gallery") < first_image
    assert real.index("**YADE studies**") < first_image and real.index("**Clumps**") < first_image


def test_a_chunked_study_shows_its_cells_and_its_size_verdicts(tmp_path):
    study = tmp_path / "studies" / "size_2d"
    study.mkdir(parents=True)
    (study / "headline.md").write_text("# Headline\n\nintro\n\n| shape | sigma (kPa) |\n|---|---|\n| rhombus | 1600 |\n")
    fit = {"phi_inf": 39.55, "phi_inf_half_width": 3.34}
    two = {"peak_friction_deg": {"cells": [{}, {}], "extrapolation": fit}}  # the sizes in the series
    one = {"peak_friction_deg": {"cells": [{}], "extrapolation": {"phi_inf": float("nan")}}}
    (study / "size.json").write_text(json.dumps([
        {"shape": "seed2_rhombus", "confining_stress_pa": 1.6e6, "converged_at": 1600, **two},
        {"shape": "seed2_circular", "confining_stress_pa": 1.6e6, "converged_at": None, **two},
        {"shape": "spheres", "confining_stress_pa": 1.6e6, "converged_at": None, **one}]))
    text = report.report(tmp_path)
    assert "| rhombus | 1600 |" in text
    assert ("Size convergence (size_2d/size.md, fig_size.png): seed2_rhombus at 1600 kPa: 1600, at N -> infinity "
            "(N^(-1/d) fit) peak 39.5 +- 3.3; seed2_circular at 1600 kPa: not converged, at N -> infinity (N^(-1/d) "
            "fit) peak 39.5 +- 3.3; spheres at 1600 kPa: one size (no step judged)") in text
    series = tmp_path / "studies" / "size_2d_periodic"  # a series over several studies' runs: no headline of its own
    series.mkdir()
    (series / "size.json").write_text(json.dumps([{"shape": "seed2_circular", "confining_stress_pa": 1.6e6,
                                                   "converged_at": None, **two}]))
    assert ("Size convergence (size_2d_periodic/size.md, fig_size.png): seed2_circular at 1600 kPa: not converged"
            in report.report(tmp_path))


def test_the_scene_comparison_shows_which_scene_gives_the_critical_values(tmp_path):
    study = tmp_path / "studies" / "walls_vs_periodic"
    study.mkdir(parents=True)
    cell = {"shape": "seed2_rhombus", "confining_stress_pa": 1.6e6, "particles": 800, "pairs": 3,
            "critical_runs_a": 1, "critical_mean_a": 23.1, "critical_half_width_a": float("inf"),
            "critical_runs_b": 3, "critical_mean_b": 25.04, "critical_half_width_b": 1.26, "verdict": "cell"}
    (study / "scenes.json").write_text(json.dumps({"labels": ["walls", "cell"], "cells": [cell]}))
    assert ("seed2_rhombus 1600 kPa n800: walls 1/3 23.1, cell 3/3 25.0 +- 1.3 -> cell") in report.report(tmp_path)


def test_a_loading_length_check_shows_how_many_runs_met_the_criterion_at_each_length(tmp_path):
    study = tmp_path / "studies" / "strain_length_periodic"
    study.mkdir(parents=True)
    cell = {"shape": "seed2_rhombus", "confining_stress_pa": 1.6e6, "particles": 2000, "seeds": 2, "reached_at_cut": 0,
            "reached_at_end": 1, "end_angle_change_deg": {"mean": -0.2735, "half_width": 7.3587}}
    (study / "strain_length.json").write_text(json.dumps({"cut": 0.4, "runs": [], "cells": [cell]}))
    assert ("seed2_rhombus 1600 kPa n2000: criterion met in 0 of 2 at the cut, 1 of 2 at the end, end-window change "
            "-0.3 +- 7.4") in report.report(tmp_path)


def test_the_cells_judged_on_their_seeds_mean_curves_are_listed(tmp_path):
    study = tmp_path / "studies" / "cellstudy"
    study.mkdir(parents=True)
    cell = {"scene": "periodic_biaxial", "shape": "seed2_circular", "confining_stress_pa": 1.6e6, "particles": 2000,
            "inertial": 2e-4, "seeds": 6, "runs_reached": 3, "reached": True, "angle": {"mean": 16.07, "half_width": 0.28}}
    (study / "ensemble.json").write_text(json.dumps({"cells": [cell, {**cell, "reached": False, "particles": 800}]}))
    text = report.report(tmp_path)
    assert ("seed2_circular 1600 kPa n2000 I 0.0002 (periodic_biaxial): critical 16.1 +- 0.3 [6 seeds, 3 met alone]; "
            "seed2_circular 1600 kPa n800 I 0.0002 (periodic_biaxial): not critical, end window 16.1 +- 0.3") in text
    assert "size steps" not in text  # none given


def test_the_mean_curve_angle_s_size_steps_are_listed_where_both_sizes_are_critical(tmp_path):
    study = tmp_path / "studies" / "cellstudy"
    study.mkdir(parents=True)
    cell = {"scene": "periodic_biaxial", "shape": "seed2_circular", "confining_stress_pa": 1.6e6, "particles": 2000,
            "inertial": 2e-4, "seeds": 6, "runs_reached": 3, "reached": True, "angle": {"mean": 16.07, "half_width": 0.28}}
    step = {"scene": "periodic_biaxial", "shape": "seed2_circular", "confining_stress_pa": 1.6e6, "particles": 1600,
            "particles_next": 2000, "change": 0.516, "half_width": 0.29, "both_critical": True, "tolerance_deg": 1.0,
            "verdict": "within"}
    (study / "ensemble.json").write_text(json.dumps({"cells": [cell], "size_steps": [
        step, {**step, "shape": "seed2_rhombus", "both_critical": False, "verdict": "not judged"}]}))
    text = report.report(tmp_path)
    assert ("size steps of that angle: seed2_circular 1600 kPa (periodic_biaxial) 1600 -> 2000 +0.5 +- 0.3 "
            "(within, tolerance 1)") in text and "seed2_rhombus 1600 kPa (periodic_biaxial)" not in text


def _strings(obj):
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield k
            yield from _strings(v)
    elif isinstance(obj, list):
        for v in obj:
            yield from _strings(v)
    elif isinstance(obj, str):
        yield obj


def test_no_committed_result_records_a_machine_path():
    bad = []
    for path in sorted((REPO / "results").rglob("*")):
        if path.suffix == ".json":
            bad += [f"{path.relative_to(REPO)}: {s}" for s in _strings(json.loads(path.read_text()))
                    if os.path.isabs(s) or ABSOLUTE.search(s)]
        elif path.suffix in (".md", ".csv"):
            bad += [f"{path.relative_to(REPO)}: {m.group(0)}" for m in ABSOLUTE.finditer(path.read_text())]
        elif path.suffix == ".png":  # the command that made a figure, in its metadata
            from PIL import Image
            made = Image.open(path).info.get("Software", "")
            bad += [f"{path.relative_to(REPO)}: {m.group(0)}" for m in ABSOLUTE.finditer(made)]
    assert bad == []


def test_the_path_check_sees_a_machine_path():
    assert ABSOLUTE.search('"inputs": {"/srv/checkout/runs/x": 1}') and ABSOLUTE.search("made from `/home/user/runs`")
    assert not ABSOLUTE.search("runs/seed2_quick/x and $RUNS_ROOT/t and <outside>/a.csv and 1/var/2")


def test_the_cluster_jobs_left_stand_with_their_price_and_command(tmp_path):
    (tmp_path / "studies").mkdir()
    left = {"table": "yade_cases/tables/seed2_paper.table", "purpose": "seed 2 at paper scale", "lines": 120,
            "lines_for_cluster": 120, "lines_left_here": 0, "core_hours": 374.2, "longest_hours": 8.26,
            "command": "sbatch --array=12-131 scripts/slurm-array yade_cases/tables/seed2_paper.table yade_cases/biaxial.py"}
    done = {**left, "table": "yade_cases/tables/shear_box_size.table", "lines_for_cluster": 0, "command": None}
    cell = {**left, "table": "yade_cases/tables/size_2d.table", "core_hours": 12.2, "core_hours_range": [8.4, 13.1]}
    (tmp_path / "studies" / "cluster_jobs.json").write_text(json.dumps({"tables": [left, done, cell]}))
    text = report.report(tmp_path)
    assert ("- `yade_cases/tables/seed2_paper.table` (seed 2 at paper scale): 120 lines, about 374 core-hours, the "
            "longest 8.3 h; `sbatch --array=12-131 scripts/slurm-array yade_cases/tables/seed2_paper.table "
            "yade_cases/biaxial.py`") in text
    assert "about 12 core-hours (8-13 at the done lines' smallest and largest ratio of measured to estimated time)" in text
    assert "shear_box_size" not in text  # every line collected: nothing left to run


def test_the_seeds_plan_names_the_seeds_each_cell_needs_and_skips_an_angle_without_scatter(tmp_path):
    (tmp_path / "studies").mkdir()
    rows = [{"output": "peak_friction_deg", "particles": 2000, "sd": 0.76, "three_seeds_half_width": 1.9, "seeds": 5},
            {"output": "end_friction_deg", "particles": 2000, "sd": 30.0, "three_seeds_half_width": 74.52, "seeds": None},
            {"output": "critical_friction_deg", "particles": 2000, "sd": float("nan"), "three_seeds_half_width": float("inf"),
             "seeds": None}]
    plan = {"half_width_deg": 1.0, "sources": ["results/studies/size_2d/runs"],
            "cells": [{"shape": "seed2_rhombus", "confining_stress_pa": 1.6e6, "plan": rows}]}
    (tmp_path / "studies" / "seeds_plan.json").write_text(json.dumps(plan))
    text = report.report(tmp_path)
    assert ("- seed2_rhombus at 1600 kPa, 2000 particles, peak: 5 seeds (sd 0.76; three seeds give +-1.90)") in text
    assert "end window (not critical): more than 100 seeds (sd 30.00; three seeds give +-74.52)" in text
    assert "critical state: " not in text  # no run measured its scatter
    cell = tmp_path / "studies" / "size_2d_periodic"  # a scene's own plan, beside its series
    cell.mkdir()
    (cell / "seeds_plan.json").write_text(json.dumps({**plan, "cells": [{**plan["cells"][0], "plan": rows[:1]}]}))
    text = report.report(tmp_path)
    assert "(studies/seeds_plan.md: " in text and "(studies/size_2d_periodic/seeds_plan.md: " in text


def test_a_rate_series_shows_each_rates_bias_against_the_slowest_and_what_was_adopted(tmp_path):
    folder = tmp_path / "studies" / "rate_2d" / "rate"
    folder.mkdir(parents=True)
    score = lambda m, h, n: {"mean_bias": m, "ci95_half_width": h, "n": n}  # noqa: E731
    rate = {"reference_inertial": 1e-4, "samples": 3, "adopted": None, "methods": {
        "I=0.0002": {"peak_friction_deg": score(0.31, 0.42, 3), "critical_friction_deg": score(-0.2, 0.9, 2)},
        "I=0.0005": {"peak_friction_deg": score(0.9, 1.5, 3), "critical_friction_deg": score(float("nan"), float("inf"), 0)}}}
    (folder / "rate.json").write_text(json.dumps(rate))
    text = report.report(tmp_path)
    assert ("- loading rate (studies/rate_2d/rate/rate.json, fig_rate.png; 3 samples, each loaded at every rate from one "
            "preparation): bias against its run at I = 0.0001, mean +- 95 % [samples]: I=0.0002 peak +0.31 +- 0.42 [3], "
            "critical -0.20 +- 0.90 [2]; I=0.0005 peak +0.90 +- 1.50 [3], critical - [0]; adopted: none (the slowest rate)") in text


def test_a_study_shows_its_largest_sff_errors_over_its_runs(tmp_path):
    study = tmp_path / "studies" / "size_3d"
    study.mkdir(parents=True)
    cols = ("run,peak_friction_deg,critical_friction_deg,critical_reached,sff_first_order_error_peak,"
            "sff_first_order_error_late,sff_exact_error_peak,sff_exact_error_late\n")
    (study / "summary.csv").write_text(cols + "a,26.1,18.4,True,0.0061,-0.0072,0.002,\n"
                                              "b,25.5,18.0,True,-0.0105,0.001,-0.0047,0.0041\n")
    text = report.report(tmp_path)  # the largest |error| of each column, in per cent; a missing cell is skipped
    assert "- `size_3d`: a 26.1/18.4, b 25.5/18.0" in text
    assert "  - SFF, largest |relative error| (peak / late): first order 1.1 % / 0.7 % [2 runs], exact 0.5 % / 0.4 % [2 runs]" in text
    (study / "summary.csv").write_text("run,peak_friction_deg,critical_friction_deg,critical_reached\na,26.1,18.4,True\n")
    assert "SFF, largest" not in report.report(tmp_path)  # a summary made before the columns: no line


def test_the_headline_grid_comes_first_among_the_studies(tmp_path):
    study = tmp_path / "studies"
    (study / "size_2d").mkdir(parents=True)
    (study / "size_2d" / "summary.csv").write_text("run,peak_friction_deg,critical_friction_deg,critical_reached\na,26.1,18.4,True\n")
    (study / "grid.md").write_text("# Headline grid\n\nintro\n\n## seed 2: shapes\n\n| shape |\n|---|\n| rhombus |\n")
    text = report.report(tmp_path)
    assert "Headline grid (studies/grid.md):\n\nintro\n\n*seed 2: shapes*\n\n| shape |\n|---|\n| rhombus |\n" in text
    assert text.index("Headline grid") < text.index("- `size_2d`: a 26.1/18.4")
