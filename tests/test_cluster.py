"""The cluster tables priced (studies/cluster.py): lines left, core-hours by study-chunk's estimate
with the calibration table's coefficients, and the SLURM command of exactly those lines."""
import json

import pytest

from shapes import records
from studies import chunks, cluster
from yade_cases import table as tables


def test_seed2s_table_is_priced_with_the_size_series_coefficients_and_submits_every_line(tmp_path, monkeypatch):
    """While the walled paper table has no collected line (a results folder holding the size series alone),
    its price uses the size series' coefficients and its command sends every line."""
    monkeypatch.setenv("RUNS_ROOT", str(tmp_path / "runs"))  # no run folder of this machine's: every line whole
    results = tmp_path / "results"
    results.mkdir()
    (results / "size_2d").symlink_to(records.STUDIES / "size_2d")
    row = cluster.price("seed2_paper", results_dir=results)
    lines = chunks.launcher.table_lines(records.REPO / row["table"])
    size_2d = records.REPO / "yade_cases/tables/size_2d.table"
    _, _, cost = chunks.status(size_2d, chunks.results_folder(size_2d))
    assert row["lines"] == len(lines) == 144  # 8 shapes x 5 pressures x 3 seeds, and seeds 4-6 at 1.6 MPa
    assert row["lines_for_cluster"] == 144
    assert row["core_hours"] == pytest.approx(sum(chunks.estimate_seconds(ln, cost) for ln in lines) / 3600, abs=0.05)
    # its range: every line at the smallest and the largest ratio of the size series' lines (their medians' own misses)
    ranges = [chunks.estimate_range(ln, cost) for ln in lines]
    assert row["core_hours_range"] == pytest.approx([sum(r[k] for r in ranges) / 3600 for k in (0, 1)], abs=0.05)
    assert row["core_hours_range"][0] < row["core_hours"] < row["core_hours_range"][1]
    # the walled 2D lines cost more than the cost study's default: the coefficient is above 1
    default = sum(chunks.estimate_seconds(ln, chunks.DEFAULT_COST) for ln in lines) / 3600
    assert row["core_hours"] > 1.2 * default and row["priced_with"].startswith("size_2d's")
    assert row["command"] == ("sbatch --array=12-155 scripts/slurm-array yade_cases/tables/seed2_paper.table "
                              "yade_cases/biaxial.py")
    assert row["longest_line"].startswith("rhombus_100kPa")  # four discs a clump, four times the steps of 1.6 MPa


def test_the_paper_table_in_the_cell_is_an_entry_of_its_own_priced_by_its_own_runs(tmp_path, monkeypatch):
    """seed2_paper in the periodic cell: its collected lines (results/studies/seed2_paper_periodic_biaxial) are
    left out and price the rest; the walled entry's lines are the table's, whatever the cell collected; the
    command runs the cell's scene (whose run folders are apart from the walls': test_records_paths)."""
    monkeypatch.setenv("RUNS_ROOT", str(tmp_path))
    cell, walls = cluster.price("seed2_paper_periodic_biaxial"), cluster.price("seed2_paper")
    assert cell["table"] == walls["table"] == "yade_cases/tables/seed2_paper.table"
    path = records.REPO / cell["table"]
    lines = chunks.launcher.table_lines(path)
    done, todo, cost = chunks.status(path, records.STUDIES / "seed2_paper_periodic_biaxial", "periodic_biaxial")
    assert len(done) >= 3 and cell["lines_for_cluster"] == len(todo) == len(lines) - len(done)
    calib_done, _, calib = chunks.status(records.REPO / "yade_cases/tables/walls_vs_periodic.table",
                                         records.STUDIES / "walls_vs_periodic")
    own = {t for t in cost if t}  # the templates with collected (or carried) lines price themselves, the calibration the rest
    carried = sum(1 for ln in todo if chunks.carried_progress(records.STUDIES / "seed2_paper_periodic_biaxial", ln))
    assert cell["priced_with"] == (f"seed2_paper_periodic_biaxial's {len(done)} collected"
                                   + (f" and {carried} carried" if carried else "") + f" lines for their {len(own)} "
                                   f"templates, walls_vs_periodic's {len(calib_done)} collected lines for the rest")
    merged = {**calib, **{t: cost[t] for t in own}}
    assert cell["core_hours"] == pytest.approx(sum(chunks.estimate_seconds(ln, merged) for ln in todo) / 3600, abs=0.05)
    # a line whose template has collected (or carried) lines is priced by them, any other by the calibration
    # (since 2026-12-25 every shape at 1.6 MPa has its own, so the first kind is never empty)
    mine = [ln for ln in todo if ln["templates"] in own]
    assert mine and all(chunks.estimate_seconds(ln, merged) == chunks.estimate_seconds(ln, cost) for ln in mine)
    assert all(chunks.estimate_seconds(ln, merged) == chunks.estimate_seconds(ln, calib)
               for ln in todo if ln["templates"] not in own)
    assert cell["command"] == ("sbatch --array="
                               + tables.line_ranges([ln["line"] for ln in todo])
                               + " scripts/slurm-array yade_cases/tables/seed2_paper.table yade_cases/periodic_biaxial.py")
    assert walls["command"].startswith("sbatch --array=") and "seed2_paper" in cluster.stems()


def test_the_command_runs_only_the_lines_left(tmp_path):
    t = tmp_path / "s.table"
    t.write_text("# a comment\ndescription n\na 10\nb 20\nc 30\n")
    assert cluster.command(t, "yade_cases/biaxial.py", [3, 5]).split()[:2] == ["sbatch", "--array=3,5"]
    with pytest.raises(tables.TableError, match=r"lines \[99\] are not runs of it \(its runs are lines 3-5\)"):
        tables.sbatch_command(t, "x.py", [4, 99])


def test_the_written_table_names_every_cluster_table(tmp_path, monkeypatch):
    monkeypatch.setenv("RUNS_ROOT", str(tmp_path / "runs"))
    assert cluster.main(["--out", str(tmp_path)]) == 0
    rows = json.loads((tmp_path / "cluster_jobs.json").read_text())["tables"]
    assert [r["table"] for r in rows] == [f"yade_cases/tables/{cluster.table_of(s)}.table" for s in cluster.CLUSTER]
    md = (tmp_path / "cluster_jobs.md").read_text()
    assert all(f"`{r['command']}`" in md for r in rows if r["command"])
    prov = json.loads((tmp_path / "cluster_jobs_provenance.json").read_text())
    assert "yade_cases/tables/size_2d.table" in prov["inputs"]


def toy(tmp_path):
    """A series table of four 2D disc lines (none collected), two of them longer than a chunk at
    the default coefficients, and its CLUSTER entry."""
    tables = tmp_path / "tables"
    tables.mkdir()
    (tables / "toy.table").write_text("# a comment line\ndescription templates n strain sigma3 inertial\n"
                                      "small1 'spheres' 400 0.4 1.6e6 2e-4\nbig1 'spheres' 320000 0.4 1.6e6 2e-4\n"
                                      "small2 'spheres' 800 0.4 1.6e6 2e-4\nbig2 'spheres' 160000 0.4 1.6e6 2e-4\n")
    return tables, {"toy": ("yade_cases/biaxial.py", None, "a toy series", "long")}


def test_a_series_run_here_sends_only_its_lines_longer_than_a_chunk(tmp_path, monkeypatch):
    monkeypatch.setenv("RUNS_ROOT", str(tmp_path / "runs"))  # no run folder: every line left is whole
    tables, entry = toy(tmp_path)
    lines = chunks.launcher.table_lines(tables / "toy.table")
    hours = {ln["description"]: chunks.estimate_seconds(ln, chunks.DEFAULT_COST) / 3600 for ln in lines}
    assert hours["big2"] > chunks.CHUNK_HOURS > hours["small2"]  # the toy has lines of either kind
    row = cluster.price("toy", entry, tables, tmp_path / "results")
    assert (row["lines"], row["lines_for_cluster"], row["lines_left_here"]) == (4, 2, 2)
    assert row["core_hours"] == pytest.approx(hours["big1"] + hours["big2"], abs=0.05)
    assert row["command"].split()[:2] == ["sbatch", "--array=4,6"]  # the big lines' physical line numbers
    assert row["longest_line"] == "big1" and row["priced_with"].startswith("the default coefficients")
    assert row["core_hours_range"] is None and " (no range) |" in cluster.markdown([row])  # no done line: no range
    every = cluster.price("toy", {"toy": (*entry["toy"][:3], "all")}, tables, tmp_path / "results")
    assert every["lines_for_cluster"] == 4 and every["command"].split()[1] == "--array=3-6"


def test_a_line_resumed_here_is_priced_whole_for_the_cluster_and_no_run_folder_is_an_input(tmp_path, monkeypatch):
    # a cluster starts the line afresh (this machine's checkpoint is not on its file system), so the
    # committed price is the same whichever run folders this machine still has
    monkeypatch.setenv("RUNS_ROOT", str(tmp_path / "runs"))
    tables, entry = toy(tmp_path)
    before = cluster.price("toy", entry, tables, tmp_path / "results")
    run = tmp_path / "runs" / "biaxial" / "toy" / "big2"
    run.mkdir(parents=True)
    (run / "history.csv").write_text("x,wall_seconds\n0.1,5\n0.2,9\n")
    (run / "checkpoint.json").write_text(json.dumps({"state_file": "snap_001.yade", "n_rows": 2}))
    line = next(ln for ln in chunks.launcher.table_lines(tables / "toy.table") if ln["description"] == "big2")
    assert chunks.left_fractions("toy", "yade_cases/biaxial.py", [line])["big2"] < 1  # here, the chunk would resume it
    row = cluster.price("toy", entry, tables, tmp_path / "results")
    whole = [chunks.estimate_seconds(ln, chunks.DEFAULT_COST) / 3600 for ln in chunks.launcher.table_lines(
        tables / "toy.table") if ln["description"] in ("big1", "big2")]
    assert row == before and row["core_hours"] == pytest.approx(sum(whole), abs=0.05)
    assert not any(p.is_relative_to(tmp_path / "runs") for p in cluster.inputs(entry, tables, tmp_path / "results"))


def test_a_carried_line_is_priced_whole_at_the_coefficient_its_progress_measured(tmp_path, monkeypatch):
    # the pack (committed) says big2 ran to x = 0.2 in twice the default's estimate of that much: the cluster
    # still starts it afresh, at twice the default's price, and the pack is an input of the price
    from studies import carry
    monkeypatch.setenv("RUNS_ROOT", str(tmp_path / "runs"))
    tables, entry = toy(tmp_path)
    lines = {ln["description"]: ln for ln in chunks.launcher.table_lines(tables / "toy.table")}
    before = cluster.price("toy", entry, tables, tmp_path / "results")
    run = tmp_path / "runs" / "big2"
    run.mkdir(parents=True)
    spent = 2 * chunks.estimate_seconds(chunks.cut(lines["big2"], 0.2), chunks.DEFAULT_COST)
    (run / "history.csv").write_text(f"x,wall_seconds\n0.1,5\n0.2,{spent}\n")
    (run / "checkpoint.json").write_text(json.dumps({"state_file": "snap_001.yade", "n_rows": 2, "iter": 10}))
    (run / "snap_001.yade").write_bytes(b"state")
    pack = carry.pack(run, carry.pack_path(tmp_path / "results" / "toy", "big2"), chunks.line_key(lines["big2"]))
    row = cluster.price("toy", entry, tables, tmp_path / "results")
    whole = sum(chunks.estimate_seconds(lines[d], chunks.DEFAULT_COST) for d in ("big1", "big2")) / 3600
    assert before["core_hours"] == pytest.approx(whole, abs=0.05) and row["core_hours"] == pytest.approx(2 * whole, abs=0.05)
    assert pack / carry.MANIFEST in cluster.inputs(entry, tables, tmp_path / "results")
    assert row["priced_with"] == "toy's 0 collected and 1 carried lines"
