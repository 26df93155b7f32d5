"""shapes.records: the roots and the portable names that provenance records hold."""
import json
import sys
from pathlib import Path

from shapes import records
from shapes.records import paths


def test_roots_follow_the_environment(monkeypatch, tmp_path):
    monkeypatch.delenv("RUNS_ROOT", raising=False)
    monkeypatch.delenv("SAMPLES_ROOT", raising=False)
    assert paths.runs_root() == paths.REPO / "runs"
    assert paths.samples_root() == paths.REPO / "runs" / "samples"
    assert (paths.REPO / "shapes" / "records" / "paths.py").is_file()
    monkeypatch.setenv("RUNS_ROOT", str(tmp_path / "r"))
    assert paths.runs_root() == tmp_path / "r"
    assert paths.samples_root() == tmp_path / "r" / "samples"
    monkeypatch.setenv("SAMPLES_ROOT", str(tmp_path / "s"))
    assert paths.samples_root() == tmp_path / "s"


def test_portable_names(monkeypatch, tmp_path):
    monkeypatch.delenv("SAMPLES_ROOT", raising=False)
    monkeypatch.delenv("RUNS_ROOT", raising=False)
    assert paths.portable_path(paths.REPO / "results" / "a.csv") == "results/a.csv"
    assert paths.portable_path(paths.REPO / "runs" / "t" / "x") == "runs/t/x"
    assert paths.portable_path(paths.REPO / "runs" / "samples" / "k.npz") == "$SAMPLES_ROOT/k.npz"
    monkeypatch.setenv("RUNS_ROOT", str(tmp_path / "r"))
    assert paths.portable_path(tmp_path / "r" / "t" / "x") == "$RUNS_ROOT/t/x"
    assert paths.portable_path(tmp_path / "elsewhere.csv") == "<outside>/elsewhere.csv"
    rec = {str(tmp_path / "r" / "t"): [str(paths.REPO / "shapes"), "plain words", 3]}
    assert paths.portable(rec) == {"$RUNS_ROOT/t": ["shapes", "plain words", 3]}
    # files outside every root keep the part of their paths that tells them apart
    loose = {str(tmp_path / "x" / "a" / "s.json"): 1, str(tmp_path / "x" / "b" / "s.json"): 2}
    assert paths.portable(loose) == {"<outside>/a/s.json": 1, "<outside>/b/s.json": 2}


def test_provenance_names_inputs_and_code_relative(tmp_path, monkeypatch):
    monkeypatch.setenv("RUNS_ROOT", str(tmp_path / "runs"))
    data = tmp_path / "runs" / "t" / "summary.json"
    data.parent.mkdir(parents=True)
    data.write_text("{}")
    script = paths.REPO / "scripts" / "figures"
    rec = records.provenance([data, paths.REPO / "environment.txt"], {"out": str(paths.REPO / "results" / "x")},
                             command=[str(script), str(tmp_path / "runs" / "t")])
    assert rec["inputs"] == {"$RUNS_ROOT/t/summary.json": records.sha256(data),
                             "environment.txt": records.sha256(paths.REPO / "environment.txt")}
    assert rec["command"] == ["scripts/figures", "$RUNS_ROOT/t"]
    assert rec["parameters"] == {"out": "results/x"}
    assert rec["code"]["scripts/figures"] == records.sha256(script)
    assert rec["code"]["shapes/records/files.py"] == records.sha256(paths.REPO / "shapes" / "records" / "files.py")
    text = json.dumps(rec)
    assert str(tmp_path) not in text and str(paths.REPO) not in text
    assert all(not Path(k).is_absolute() for k in rec["code"]) and "shapes.records.files" in sys.modules


def test_a_run_file_is_named_by_its_committed_copy_only_when_the_bytes_agree(tmp_path, monkeypatch):
    from shapes.records import paths as record_paths
    monkeypatch.setenv("RUNS_ROOT", str(tmp_path / "runs"))
    committed = record_paths.STUDIES / "size_2d" / "runs" / "circular_1600kPa_n1600_seed1" / "summary.json"
    run = record_paths.table_runs("yade_cases/tables/size_2d.table", "yade_cases/biaxial.py") / "circular_1600kPa_n1600_seed1"
    assert run == tmp_path / "runs" / "biaxial" / "size_2d" / "circular_1600kPa_n1600_seed1"
    run.mkdir(parents=True)
    (run / "summary.json").write_bytes(committed.read_bytes())
    assert record_paths.collected_copy(run / "summary.json") == committed
    assert record_paths.portable_path(record_paths.collected_copy(run / "summary.json")) == (
        "results/studies/size_2d/runs/circular_1600kPa_n1600_seed1/summary.json")
    (run / "summary.json").write_text("{}")  # changed since it was collected: the machine's file it is
    assert record_paths.collected_copy(run / "summary.json") == (run / "summary.json").resolve()
    (run / "snap_000.npz").write_bytes(b"x")  # never collected
    assert record_paths.collected_copy(run / "snap_000.npz") == (run / "snap_000.npz").resolve()
    assert record_paths.collected_copy(tmp_path / "elsewhere.csv") == (tmp_path / "elsewhere.csv").resolve()


def test_a_table_run_in_its_second_scene_is_named_by_the_copy_in_that_scenes_study(tmp_path, monkeypatch):
    """seed2_paper's lines in the periodic cell are collected in results/studies/seed2_paper_periodic_biaxial;
    the same description between walls (another scene's folder) is not that copy."""
    from shapes.records import paths as record_paths
    monkeypatch.setenv("RUNS_ROOT", str(tmp_path / "runs"))
    committed = record_paths.STUDIES / "seed2_paper_periodic_biaxial" / "runs" / "circular_1600kPa_seed1" / "summary.json"
    cell = record_paths.table_runs("seed2_paper", "periodic_biaxial") / "circular_1600kPa_seed1"
    walls = record_paths.table_runs("seed2_paper", "biaxial") / "circular_1600kPa_seed1"
    for run in (cell, walls):
        run.mkdir(parents=True)
    (cell / "summary.json").write_bytes(committed.read_bytes())
    (walls / "summary.json").write_text("{}")
    assert cell != walls and record_paths.collected_copy(cell / "summary.json") == committed
    assert record_paths.collected_copy(walls / "summary.json") == (walls / "summary.json").resolve()
