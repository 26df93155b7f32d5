"""A table line as a task of a real SLURM array (issue 14, item 6): scripts/slurm-local starts a
single-node slurm-wlm, scripts/slurm-array runs the line from slurmd's spool folder, and its
summary.json equals the same line run by hand."""
import json
import os
import subprocess
import time

import pytest

from conftest import REPO
from yade_cases import launcher, table

pytestmark = [pytest.mark.yade, pytest.mark.slurm]
TABLE = "yade_cases/tables/biaxial_tiny.table"


@pytest.fixture(scope="module")
def slurm():
    """SLURM_CONF of a running single-node SLURM (started here, stopped after the module)."""
    res = subprocess.run([str(REPO / "scripts" / "slurm-local"), "start"], capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, f"scripts/slurm-local start failed:\n{res.stderr}"
    conf = res.stdout.strip().removeprefix("export SLURM_CONF=")
    yield conf
    subprocess.run([str(REPO / "scripts" / "slurm-local"), "stop"], capture_output=True, timeout=60)


def test_a_table_line_under_sbatch_equals_the_line_run_by_hand(slurm, tmp_path):
    line = next(r["line"] for r in table.read_all(REPO / TABLE) if r["description"] == "tiny")
    env = {**os.environ, "SLURM_CONF": slurm, "RUNS_ROOT": str(tmp_path / "slurm"),
           "SAMPLES_ROOT": str(tmp_path / "samples")}
    env.pop("YADE_CASES_REPO", None)  # the task finds the repository from the submit folder
    cmd = table.sbatch_command(REPO / TABLE, "yade_cases/biaxial.py")
    assert cmd[1] == "--array=3-7"  # the runnable physical lines of the table; this test submits one
    sub = subprocess.run(["sbatch", "--wait", f"--array={line}", "--output", str(tmp_path / "task-%a.log"),
                          "scripts/slurm-array", TABLE, "yade_cases/biaxial.py"],
                         cwd=REPO, env=env, capture_output=True, text=True, timeout=900)
    log = (tmp_path / f"task-{line}.log").read_text() if (tmp_path / f"task-{line}.log").exists() else ""
    assert sub.returncode == 0, f"sbatch: {sub.stdout}{sub.stderr}\ntask log:\n{log[-3000:]}"
    by_slurm = json.loads((tmp_path / "slurm" / "biaxial" / "biaxial_tiny" / "tiny" / "summary.json").read_text())
    res = launcher.run(REPO / "yade_cases" / "biaxial.py", cwd=tmp_path, timeout=900,
                       env={"RUNS_ROOT": str(tmp_path / "hand"), "SAMPLES_ROOT": str(tmp_path / "samples"),
                            "YADE_BATCH": f"{REPO / TABLE}:{line}"})
    assert res.returncode == 0, res.stdout[-2000:] + res.stderr[-2000:]
    by_hand = json.loads((tmp_path / "hand" / "biaxial" / "biaxial_tiny" / "tiny" / "summary.json").read_text())
    assert by_slurm["status"] == "done" and by_slurm["sample_cache"] == "miss" and by_hand["sample_cache"] == "hit"
    assert {k: v for k, v in by_slurm.items() if k != "sample_cache"} == \
        {k: v for k, v in by_hand.items() if k != "sample_cache"}


def test_a_faulty_line_fails_the_task_before_yade_starts(slurm, tmp_path):
    bad = tmp_path / "bad.table"
    bad.write_text("description n\nok 10\n../../x 20\n")
    env = {**os.environ, "SLURM_CONF": slurm, "RUNS_ROOT": str(tmp_path / "runs")}
    sub = subprocess.run(["sbatch", "--wait", "--array=3", "--output", str(tmp_path / "task.log"),
                          "scripts/slurm-array", str(bad), "yade_cases/biaxial.py"],
                         cwd=REPO, env=env, capture_output=True, text=True, timeout=300)
    assert sub.returncode != 0
    assert "line 3, column 'description'" in (tmp_path / "task.log").read_text()
    assert not (tmp_path / "runs").exists()


def test_a_task_stopped_before_its_time_limit_checkpoints_and_the_same_command_resumes_it(slurm, tmp_path):
    """What scripts/slurm-array's --signal=B:TERM@600 does at a partition's time limit, sent by hand
    (scancel --batch --signal=TERM, so the test does not wait for a limit): the run checkpoints
    between two steps and the task ends; the same sbatch command again resumes it to the end."""
    t = tmp_path / "long.table"
    t.write_text("description templates dim n strain snapshots history_every inertial seed\n"
                 "long 'spheres' 2 200 0.3 30 100 2e-4 1\n")  # about a minute of loading on one core
    env = {**os.environ, "SLURM_CONF": slurm, "RUNS_ROOT": str(tmp_path / "runs"),
           "SAMPLES_ROOT": str(tmp_path / "samples")}
    submit = ["sbatch", "--array=2", "--output", str(tmp_path / "task-%a.log"), "scripts/slurm-array", str(t),
              "yade_cases/biaxial.py"]
    sub = subprocess.run([*submit[:1], "--parsable", *submit[1:]], cwd=REPO, env=env, capture_output=True, text=True,
                         timeout=60)
    assert sub.returncode == 0, sub.stderr
    job, log = sub.stdout.strip().split(";")[0], tmp_path / "task-2.log"
    for _ in range(240):  # the loading has begun: a checkpoint exists to resume from
        if log.is_file() and "loading:" in log.read_text():
            break
        time.sleep(0.5)
    assert "loading:" in log.read_text(), log.read_text()[-2000:]
    subprocess.run(["scancel", "--batch", "--signal=TERM", job], env=env, check=True, timeout=30)
    for _ in range(240):
        if not (queued := subprocess.run(["squeue", "-h", "-j", job], env=env, capture_output=True, text=True).stdout.strip()):
            break
        time.sleep(0.5)
    assert not queued, f"job {job} still queued 2 min after SIGTERM: {queued}"
    run = tmp_path / "runs" / "biaxial" / "long" / "long"
    first = json.loads((run / "summary.json").read_text())
    assert first["status"].startswith("interrupted by SIGTERM"), first["status"]
    assert (run / "checkpoint.json").is_file()
    again = subprocess.run(["sbatch", "--wait", *submit[1:]], cwd=REPO, env=env, capture_output=True, text=True,
                           timeout=600)
    assert again.returncode == 0, again.stdout + again.stderr + log.read_text()[-2000:]
    assert "resumed from" in log.read_text()
    assert json.loads((run / "summary.json").read_text())["status"] == "done"
