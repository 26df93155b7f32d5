"""The paper workflow (scripts/workflow.py behind scripts/reproduce): its cache, resume and force
semantics on toy steps, the real step list's consistency, and the report's provenance."""
import importlib.util
import sys

import pytest

from conftest import REPO

spec = importlib.util.spec_from_file_location("workflow", REPO / "scripts" / "workflow.py")
wf = sys.modules.setdefault("workflow", importlib.util.module_from_spec(spec))
spec.loader.exec_module(wf)


@pytest.fixture
def toy(tmp_path, monkeypatch):
    """Two steps in tmp_path: a copies in.txt (code: code.py), b doubles a's output, unless
    the file 'fail_b' exists."""
    (tmp_path / "in.txt").write_text("x\n")
    (tmp_path / "code.py").write_text("# v1\n")
    steps = [wf.Step("make_a", [["sh", "-c", "echo run >> log_a; cp in.txt a.txt"]], ["in.txt"], ["code.py"], ["a.txt"], 1),
             wf.Step("make_b", [["sh", "-c", "test ! -e fail_b && echo run >> log_b && cat a.txt a.txt > b.txt"]],
                     ["a.txt"], [], ["b.txt"], 1)]
    monkeypatch.setattr(wf, "REPO", tmp_path)
    monkeypatch.setattr(wf, "steps", lambda full: steps)
    monkeypatch.setenv("RUNS_ROOT", str(tmp_path / "runs"))
    return tmp_path


def runs_of(root, name):
    p = root / f"log_{name}"
    return len(p.read_text().splitlines()) if p.exists() else 0


def test_a_second_run_only_checks_the_cache(toy):
    assert wf.main([]) == 0 and wf.main([]) == 0
    assert (runs_of(toy, "a"), runs_of(toy, "b")) == (1, 1)
    assert (toy / "b.txt").read_text() == "x\nx\n"


def test_a_changed_input_reruns_its_step_and_those_downstream(toy):
    wf.main([])
    (toy / "in.txt").write_text("y\n")
    wf.main([])
    assert (runs_of(toy, "a"), runs_of(toy, "b")) == (2, 2) and (toy / "b.txt").read_text() == "y\ny\n"


def test_changed_code_or_force_rerun_downstream_only_if_outputs_changed(toy):
    wf.main([])
    (toy / "code.py").write_text("# v2\n")  # a reruns, its output is the same: b stays cached
    wf.main([])
    wf.main(["--force", "make_a"])
    assert (runs_of(toy, "a"), runs_of(toy, "b")) == (3, 1)


def test_an_interrupted_step_keeps_its_outputs_and_a_forced_one_starts_clean(toy, monkeypatch):
    step = wf.Step("make_a", [["sh", "-c", "cat a.txt > seen.txt 2>/dev/null; cp in.txt a.txt"]], ["in.txt"], [], ["a.txt"], 1)
    monkeypatch.setattr(wf, "steps", lambda full: [step])
    wf.main([])
    (toy / "a.txt").write_text("partial\n")  # as a killed step leaves it: stamp 'started', same key
    st = wf.Stamps(toy / "runs" / ".reproduce" / "quick")
    st.put("make_a", **(st.get("make_a") | {"state": "started"}))
    wf.main([])
    assert (toy / "seen.txt").read_text() == "partial\n"  # resumed on what was there
    (toy / "in.txt").write_text("changed\n")  # a new key: the step starts from clean outputs
    wf.main([])
    assert (toy / "seen.txt").read_text() == ""
    wf.main(["--force", "make_a"])  # forced: from clean outputs too
    assert (toy / "seen.txt").read_text() == "" and (toy / "a.txt").read_text() == "changed\n"
    # the previous output, set aside outside the outputs' folders (results/ stays as git has it)
    assert (toy / "runs" / ".reproduce" / "stale" / "a.txt").read_text() == "changed\n"
    assert not list(toy.glob("*.stale"))


def test_adopted_outputs_count_as_done(toy):
    (toy / "a.txt").write_text("from the cluster\n")
    assert wf.main(["--adopt", "make_a"]) == 0
    assert runs_of(toy, "a") == 0 and (toy / "b.txt").read_text() == "from the cluster\nfrom the cluster\n"
    assert wf.main([]) == 0 and runs_of(toy, "a") == 0  # cached from then on


def test_a_failed_step_keeps_the_finished_ones_and_resumes(toy, capsys):
    (toy / "fail_b").write_text("")
    assert wf.main([]) == 1
    assert "make_b failed" in capsys.readouterr().err
    (toy / "fail_b").unlink()
    assert wf.main([]) == 0
    assert (runs_of(toy, "a"), runs_of(toy, "b")) == (1, 1)


def test_a_step_reruns_when_a_module_its_command_imports_changes(toy, monkeypatch):
    for rel, text in (("pkg/__init__.py", ""), ("pkg/lib.py", "X = 1\n"), ("pkg/main.py", "from . import lib\n")):
        (toy / rel).parent.mkdir(exist_ok=True)
        (toy / rel).write_text(text)
    step = wf.Step("make_a", [[sys.executable, "-m", "pkg.main"], ["sh", "-c", "echo run >> log_a; echo x > out"]], [], [], ["out"], 1)
    monkeypatch.setattr(wf, "steps", lambda full: [step])
    assert wf.step_code(step, toy) == ["pkg/__init__.py", "pkg/lib.py", "pkg/main.py"]
    wf.main([])
    wf.main([])
    (toy / "pkg" / "lib.py").write_text("X = 2\n")  # imported, never named by the step
    wf.main([])
    assert runs_of(toy, "a") == 2


def test_a_data_file_a_command_names_is_not_code_even_where_its_text_names_a_module(tmp_path):
    for rel, text in (("pkg/__init__.py", ""), ("pkg/main.py", ""), ("pkg/other.py", ""),
                      ("run.sh", "#!/bin/sh\npython -m pkg.main\n"), ("REPORT.md", "made by `python -m pkg.other`\n")):
        (tmp_path / rel).parent.mkdir(exist_ok=True)
        (tmp_path / rel).write_text(text)
    step = wf.Step("s", [["run.sh", "--out", "REPORT.md"]], [], [], ["REPORT.md"], 1)
    # the script and the module it runs; the output it names (REPORT.md quotes another module) is not code
    assert wf.step_code(step, tmp_path) == ["pkg/__init__.py", "pkg/main.py", "run.sh"]


def test_the_real_steps_code_is_their_commands_import_closure():
    by_name = {s.name: wf.step_code(s) for s in wf.steps(False)}
    assert {"scripts/make-clumps", "scripts/environment.sh", "shapes/clumps/cli.py", "shapes/geometry3d/solids.py",
            "shapes/records/files.py"} <= set(by_name["clumps_2d"])
    assert "analysis/report.py" in by_name["report"] and not any(c.startswith("yade_cases") for c in by_name["report"])
    scene = set(by_name["seed2_quick_runs"])
    assert {"yade_cases/biaxial.py", "yade_cases/scene.py", "shapes/clumps/sphere_union.py"} <= scene
    assert not any(c.startswith("analysis/fig_") for c in scene)


def test_an_unknown_forced_step_is_named(toy, capsys):
    with pytest.raises(SystemExit):
        wf.main(["--force", "make_c"])
    assert "make_c" in capsys.readouterr().err


def test_the_derived_analysis_files_do_not_change_a_runs_key(tmp_path):
    (tmp_path / "r").mkdir()
    (tmp_path / "r" / "history.csv").write_text("1\n")
    before = wf.digest(["r"], tmp_path)
    (tmp_path / "r" / "analysis.csv").write_text("derived\n")
    assert wf.digest(["r"], tmp_path) == before
    (tmp_path / "r" / "history.csv").write_text("2\n")
    assert wf.digest(["r"], tmp_path) != before


@pytest.mark.parametrize("full", [False, True])
def test_every_input_and_code_path_exists_or_is_made_by_an_earlier_step(full):
    made = []
    for step in wf.steps(full):
        for p in step.inputs:
            p = p.replace("{runs}", "runs")
            from_earlier = any(p == o or p.startswith(o.replace("{runs}", "runs").rstrip("/") + "/") for o in made)
            assert from_earlier or list(REPO.glob(p)) or (REPO / p).exists(), f"{step.name}: input {p}"
        code = wf.step_code(step)
        for c in code:
            assert (REPO / c).exists(), f"{step.name}: code {c}"
        assert any(c.endswith(".py") for c in code), f"{step.name}: no Python code found"
        for cmd in step.commands:
            assert cmd[0].startswith("/") or (REPO / cmd[0]).is_file(), f"{step.name}: command {cmd[0]}"
        made += [o.replace("{runs}", "runs") for o in step.outputs]


def test_every_committed_figure_names_its_script_and_inputs():
    from analysis import report
    pngs = report._current((REPO / "results").rglob("*.png"))
    assert len(pngs) > 20
    for png in pngs:
        script, inputs = report.figure_provenance(png)
        assert script.split()[0].split("/")[0] in ("scripts", "analysis", "shapes"), (png, script)
        assert isinstance(inputs, dict)
    text = report.report(REPO / "results")
    assert all(str(p.relative_to(REPO / "results")) in text for p in pngs)


def test_table_lines_give_the_physical_line_numbers_yade_batch_takes(tmp_path):
    from yade_cases import launcher
    t = tmp_path / "t.table"
    t.write_text("# a comment\ndescription n sigma3\n\na 10 1e5\n# another\nb 20 2e5\n")
    rows = launcher.table_lines(t)
    assert [(r["line"], r["description"], r["n"]) for r in rows] == [(4, "a", 10), (6, "b", 20)]
    # a study table the workflow counts: 8 shapes on lines 5-12 (three comment lines, then the header)
    quick = launcher.table_lines(REPO / "yade_cases" / "tables" / "seed2_quick.table")
    assert len(quick) == 8 and quick[0]["line"] == 5


def test_a_fresh_clone_reproduces_with_git_status_clean(tmp_path, monkeypatch):
    """No stamps yet (a fresh clone): the committed outputs are set aside outside results/, and once
    regenerated the same, git sees no change (there were *.stale folders under results/)."""
    import subprocess
    (tmp_path / "in.txt").write_text("x\n")
    (tmp_path / "results").mkdir()
    (tmp_path / "results" / "a.txt").write_text("x\n")  # as committed
    (tmp_path / ".gitignore").write_text("/runs/\n")
    git = lambda *a: subprocess.run(["git", "-C", str(tmp_path), *a], capture_output=True, text=True, check=True)  # noqa: E731
    git("init", "-q")
    git("add", ".")
    git("-c", "user.name=t", "-c", "user.email=t@t", "commit", "-qm", "outputs")
    step = wf.Step("make_a", [["sh", "-c", "mkdir -p results && cp in.txt results/a.txt"]], ["in.txt"], [],
                   ["results/a.txt"], 1)
    monkeypatch.setattr(wf, "REPO", tmp_path)
    monkeypatch.setattr(wf, "steps", lambda full: [step])
    monkeypatch.setenv("RUNS_ROOT", str(tmp_path / "runs"))
    assert wf.main([]) == 0
    assert (tmp_path / "runs" / ".reproduce" / "stale" / "results" / "a.txt").read_text() == "x\n"
    assert git("status", "--porcelain", "--ignored=no").stdout == ""


def test_a_study_steps_progress_counts_its_scenes_runs_and_shows_the_running_ones_log(tmp_path, capsys):
    """The watch of a ``<table>_runs`` step reads the run folders and the logs where scripts/batch
    puts them for that scene (shapes/records/paths.py): one run done of two, the other's last
    progress line; a run of the same table in another scene is not counted."""
    import json
    import threading
    from shapes.records import paths
    table = tmp_path / "toy.table"
    table.write_text("description n\na 400\nb 400\n")
    runs = tmp_path / "runs"
    done, running = (paths.table_runs(table, "biaxial.py", runs) / d for d in ("a", "b"))
    other = paths.table_runs(table, "periodic_biaxial", runs) / "b"
    for f in (done, running, other):
        f.mkdir(parents=True)
    for f in (done, other):
        (f / "summary.json").write_text(json.dumps({"status": "done"}))
    logs = paths.table_logs(table, "biaxial", runs)
    logs.mkdir(parents=True)
    (logs / "b.log").write_text("noise\n[biaxial b] loading: strain 0.10/0.4, stress ratio 0.5, ETA 60 s\n")
    stop = threading.Event()
    threading.Timer(0.3, stop.set).start()
    wf._watch(table, "biaxial.py", runs, stop, 0.0, every=0.1)
    err = capsys.readouterr().err
    assert "toy: 1/2 runs done" in err and "[reproduce]   [biaxial b] loading: strain 0.10/0.4" in err
    assert "2/2" not in err


def test_a_table_in_its_second_scene_is_a_study_of_its_own_with_its_scenes_run_folders():
    """seed2_paper between walls and in the periodic cell: two pairs of steps, each scene's run folders
    (shapes/records/paths.py) and results folder, neither step's outputs the other's."""
    by_name = {s.name: s for s in wf.steps(True)}
    walls, cell = by_name["seed2_paper_runs"], by_name["seed2_paper_periodic_biaxial_runs"]
    assert walls.outputs == ["{runs}/biaxial/seed2_paper"] and cell.outputs == ["{runs}/periodic_biaxial/seed2_paper"]
    assert cell.commands == [["scripts/batch", "yade_cases/tables/seed2_paper.table", "yade_cases/periodic_biaxial.py"]]
    analysis = by_name["seed2_paper_periodic_biaxial_analysis"]
    assert analysis.outputs == ["results/studies/seed2_paper_periodic_biaxial"]
    assert ["scripts/summarise-runs", "{runs}/periodic_biaxial/seed2_paper", "--out",
            "results/studies/seed2_paper_periodic_biaxial"] in analysis.commands
    assert by_name["seed2_paper_analysis"].outputs == ["results/studies/seed2_paper"]


def test_a_killed_workflow_stops_its_running_command_and_waits_for_it(tmp_path):
    """SIGTERM to the workflow reaches its step's command (a study chunk then stops its batch at a
    checkpoint), the step fails naming the command's exit status, and the handler is restored."""
    import os
    import signal
    import threading
    import time
    job = tmp_path / "job.py"
    job.write_text("import pathlib, signal, sys, time\n"
                   "def stop(signum, frame):\n"
                   "    time.sleep(0.5)\n"
                   "    pathlib.Path('stopped').write_text('')\n"
                   "    sys.exit(130)\n"
                   "signal.signal(signal.SIGTERM, stop)\n"
                   "pathlib.Path('started').write_text('')\n"
                   "time.sleep(60)\n")
    step = wf.Step("long", [[sys.executable, str(job)]], [], [], [], 1)

    def send():
        while not (tmp_path / "started").exists():
            time.sleep(0.05)
        os.kill(os.getpid(), signal.SIGTERM)
    threading.Thread(target=send, daemon=True).start()
    before = signal.getsignal(signal.SIGTERM)
    with pytest.raises(RuntimeError, match="exited with 130"):
        wf.run_step(step, tmp_path / "runs", root=tmp_path)
    assert (tmp_path / "stopped").exists() and signal.getsignal(signal.SIGTERM) is before
