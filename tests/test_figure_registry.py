"""The registry of study figures: each analysis/fig_*.py declares its scenes, and scripts/figures,
the workflow and the README's table follow; a new figure module is the one place to touch."""
import importlib.util
import json
import shutil
import subprocess
import sys

import pytest

from analysis import figures
from conftest import REPO

spec = importlib.util.spec_from_file_location("workflow", REPO / "scripts" / "workflow.py")
wf = sys.modules.setdefault("workflow", importlib.util.module_from_spec(spec))
spec.loader.exec_module(wf)


def test_every_figure_module_declares_its_scenes():
    scenes = figures.figure_scenes()
    assert set(scenes) == {p.stem[4:] for p in (REPO / "analysis").glob("fig_*.py")}
    assert scenes["friction_vs_shape"] == ("biaxial", "periodic_biaxial")
    assert "friction_vs_shape" in figures.figure_names("biaxial")
    assert "friction_vs_shape" not in figures.figure_names("direct_shear")
    assert "curves" in figures.figure_names("direct_shear")


def test_a_new_figure_module_reaches_the_names_the_readme_and_the_workflow(tmp_path):
    for p in (REPO / "analysis").glob("fig_*.py"):
        shutil.copy(p, tmp_path)
    (tmp_path / "fig_new_one.py").write_text('"""A new figure <of> something."""\nSCENES = ("direct_shear",)\n')
    assert "new_one" in figures.figure_names("direct_shear", tmp_path)
    assert "new_one" not in figures.figure_names("biaxial", tmp_path)
    assert "| `fig_new_one.png` (`analysis/fig_new_one.py`) | direct_shear | A new figure &lt;of> something. |" \
        in figures.readme_block(tmp_path)
    (tmp_path / "fig_bare.py").write_text('"""No scenes."""\n')
    with pytest.raises(ValueError, match="fig_bare.py: no SCENES"):
        figures.figure_scenes(tmp_path)


def test_the_readme_table_is_the_registrys():
    readme = (REPO / "README.md").read_text()
    assert figures.readme_block() in readme, "README is stale: python -m analysis.figures --readme README.md"


def test_the_workflow_asks_for_the_scenes_figures_and_depends_on_every_figure_module():
    steps = {s.name: s for s in wf.steps(False)}
    assert steps["seed2_quick_analysis"].commands[0][-2:] == ["--scene", "biaxial"]
    assert steps["seed1_quick_analysis"].commands[0][-2:] == ["--scene", "direct_shear"]
    code = wf.step_code(steps["seed1_quick_analysis"])
    assert {f"analysis/fig_{n}.py" for n in figures.figure_scenes()} <= set(code)


def test_an_unknown_scene_is_named():
    res = subprocess.run([sys.executable, "-m", "analysis.figures", "--names", "triaxial"], cwd=REPO,
                         capture_output=True, text=True)
    assert res.returncode == 2 and "no figure applies to scene 'triaxial'" in res.stderr and "biaxial" in res.stderr


def test_only_selects_the_run_folders_by_name(tmp_path):
    """scripts/figures --only: the runs whose name matches, listed by analysis.figures --runs-of
    (a run still going, without its summary, is left out rather than stopping the figures)."""
    for name in ("rhombus_n400_seed1", "rhombus_n800_seed1", "rhombus_n800_seed2"):
        (tmp_path / name).mkdir()
        (tmp_path / name / "params.json").write_text("{}")
    res = subprocess.run([sys.executable, "-m", "analysis.figures", "--runs-of", str(tmp_path), "--only", "_n800_"],
                         capture_output=True, text=True, cwd=REPO, timeout=60)
    assert res.returncode == 0 and res.stdout.split() == [str(tmp_path / f"rhombus_n800_seed{k}") for k in (1, 2)]
    res = subprocess.run([sys.executable, "-m", "analysis.figures", "--runs-of", str(tmp_path), "--only", "_n1600_"],
                         capture_output=True, text=True, cwd=REPO, timeout=60)
    assert res.returncode == 2 and "no run folders matching '_n1600_'" in res.stderr


def test_the_scene_of_a_size_is_read_from_its_runs_alone(tmp_path):
    """scripts/figures --only _n1600_ on a series whose n3200 run is still going (no summary yet):
    the scene comes from the matching runs, and the unfinished one does not stop the figures."""
    done = tmp_path / "circular_n1600_seed1"
    done.mkdir()
    (done / "params.json").write_text("{}")
    (done / "summary.json").write_text(json.dumps({"status": "done", "scene": "biaxial"}))
    (done / "history.csv").write_text("x,wall_seconds\n0.4,100\n")
    going = tmp_path / "circular_n3200_seed1"
    going.mkdir()
    (going / "params.json").write_text("{}")
    assert figures.scene_of(tmp_path, "_n1600_") == "biaxial"
    res = subprocess.run([sys.executable, "-m", "analysis.figures", "--names-for", str(tmp_path), "--only", "_n1600_"],
                         capture_output=True, text=True, cwd=REPO, timeout=60)
    assert res.returncode == 0 and "curves" in res.stdout.split()
    res = subprocess.run([sys.executable, "-m", "analysis.figures", "--names-for", str(tmp_path)],
                         capture_output=True, text=True, cwd=REPO, timeout=60)
    assert res.returncode == 2 and "circular_n3200_seed1: summary.json is missing" in res.stderr


def test_a_snapshot_figure_on_a_collected_copy_names_the_run_folder_and_writes_nothing(tmp_path):
    """A collected copy (results/studies/*/runs) keeps no snapshots: the figures drawn from the
    histories and analysis.csv are made from it, those that read snapshots stop before any work,
    naming the folder and where its snapshots are (exit 2, nothing written)."""
    src = REPO / "results/studies/seed2_paper_periodic_biaxial/runs/circular_800kPa_seed1"
    shutil.copytree(src, tmp_path / "runs" / src.name)
    out = tmp_path / "figures"
    res = subprocess.run([sys.executable, "-m", "analysis.fig_curves", str(tmp_path / "runs"), "--out", str(out)],
                         capture_output=True, text=True, cwd=REPO, timeout=120)
    assert res.returncode == 0, res.stderr
    rows = (out / "fig_curves.csv").read_text().splitlines()
    assert abs(float(rows[-1].split(",")[1]) - 0.4) < 1e-3  # the loading to 40 %, from history.csv
    for name in ("strong_network", "localisation", "force_pdf"):
        res = subprocess.run([sys.executable, "-m", f"analysis.fig_{name}", str(tmp_path / "runs"), "--out", str(out)],
                             capture_output=True, text=True, cwd=REPO, timeout=120)
        assert res.returncode == 2 and "Traceback" not in res.stderr
        assert f"{src.name}: no snapshots" in res.stderr and "$RUNS_ROOT" in res.stderr
        assert not (out / f"fig_{name}.png").exists()


def test_the_curves_data_keeps_at_most_about_data_rows_a_run_and_its_last():
    from analysis import fig_curves
    assert fig_curves.every(5) == [0, 1, 2, 3, 4]
    got = fig_curves.every(11619)
    assert got[0] == 0 and got[-1] == 11618 and len(got) <= fig_curves.DATA_ROWS + 1
    assert fig_curves.every(0) == []


def _runs(*cells):
    return [{"name": f"{s}_{p}_seed{k}", "summary": {"shape": s, "confining_stress_pa": p}} for s, p, k in cells]


def test_run_styles_colour_each_run_when_the_study_is_one_group_or_one_run_a_group():
    six_seeds = figures.run_styles(_runs(*[("seed2_rhombus", 1.6e6, k) for k in range(1, 7)]))
    assert [s["color"] for s in six_seeds] == [f"C{k}" for k in range(6)]
    assert {s["linestyle"] for s in six_seeds} == {"-"}
    one_each = figures.run_styles(_runs(("seed2_circular", 1e5, 1), ("seed2_circular", 2e5, 1), ("seed2_rhombus", 1e5, 1)))
    assert [s["color"] for s in one_each] == ["C0", "C1", "C2"]


def test_run_styles_colour_by_shape_and_stress_and_tell_seeds_by_line_style():
    study = _runs(("seed2_circular", 1.6e6, 1), ("seed2_circular", 1.6e6, 2), ("seed2_elongated1", 1.6e6, 1),
                  ("seed2_rhombus", 1.6e6, 1), ("seed2_rhombus", 1.6e6, 2), ("seed2_rhombus", 1.6e6, 3))
    styles = figures.run_styles(study)
    assert [s["color"] for s in styles] == ["C0", "C0", "C1", "C2", "C2", "C2"]
    assert [s["linestyle"] for s in styles] == ["-", "--", "-", "-", "--", ":"]
    # the same shape at two stresses is two groups
    two = figures.run_styles(_runs(("seed2_circular", 1e5, 1), ("seed2_circular", 1e5, 2), ("seed2_circular", 2e5, 1)))
    assert [s["color"] for s in two] == ["C0", "C0", "C1"]


def test_run_styles_never_repeat_a_colour_when_there_are_more_than_ten_groups():
    # 12 runs of 12 (shape, stress) groups, then 24 groups of two seeds: the 10-colour cycle would
    # give run 10 run 0's colour
    twelve = figures.run_styles(_runs(*[(f"shape{k}", 1.6e6, 1) for k in range(12)]))
    assert len({str(s["color"]) for s in twelve}) == 12
    pairs = figures.run_styles(_runs(*[(f"shape{k}", 1.6e6, j) for k in range(24) for j in (1, 2)]))
    colours = [str(s["color"]) for s in pairs]
    assert len(set(colours)) == 24 and colours[0] == colours[1] != colours[2]
    assert [s["linestyle"] for s in pairs[:4]] == ["-", "--", "-", "--"]
    assert figures.distinct_colours(3) == ["C0", "C1", "C2"]
