"""YADE itself, as the scenes will use it: headless, one thread, the venv's numpy, the project on
PYTHONPATH, and the linear contact law against its closed forms."""
import json
import os
import subprocess

import numpy as np
import pytest

from conftest import REPO
from yade_cases import launcher

pytestmark = pytest.mark.yade


def test_binary_collision_matches_the_linear_contact_closed_forms(run_yade):
    res = run_yade("yade_cases/binary_collision.py")  # defaults: E = 1e8 Pa, r = 1 mm, v = 0.1 m/s
    assert res["yade_version"] == "2023.02a"
    # mass of a sphere and kn = E r for two equal spheres (Ip2_FrictMat_FrictMat_FrictPhys)
    assert res["mass"] == pytest.approx(2650 * 4 / 3 * np.pi * 1e-9, rel=1e-12)
    assert res["contact_duration"] == pytest.approx(res["contact_duration_closed_form"], abs=2 * res["dt"])
    assert res["restitution"] == pytest.approx(1.0, abs=1e-6)  # no damping: elastic
    assert res["max_overlap"] == pytest.approx(res["max_overlap_closed_form"], rel=1e-3)


def test_one_thread_runs_are_bit_reproducible(run_yade):
    line = {"YADE_BATCH": f"{REPO}/yade_cases/tables/binary_collision.table:2"}
    a = run_yade("yade_cases/binary_collision.py", env=line)
    b = run_yade("yade_cases/binary_collision.py", env=line)
    assert a["description"] == "soft" and a["young"] == 5e7
    assert a["final_positions"] == b["final_positions"]


def test_a_table_line_runs_the_same_under_yade_batch_the_environment_and_the_slurm_script(tmp_path):
    """One table line, three drivers (yade-batch, YADE_BATCH=table:LINE, scripts/slurm-array), one result."""
    table = REPO / "yade_cases" / "tables" / "binary_collision.table"
    scene = REPO / "yade_cases" / "binary_collision.py"
    results = {}
    for how in ("yade-batch", "environment", "slurm"):
        root = tmp_path / how
        env = {**os.environ, "RUNS_ROOT": str(root), "PYTHONPATH": str(REPO)}
        if how == "yade-batch":
            cmd = ["yade-batch", "-j", "1", "--job-threads", "1", "-l", "3", "--log", str(tmp_path / "@.log"),
                   str(table), str(scene)]
        elif how == "environment":
            cmd = launcher.yade_command(scene)
            env["YADE_BATCH"] = f"{table}:3"
        else:
            cmd = [str(REPO / "scripts" / "slurm-array"), str(table), str(scene)]
            env["SLURM_ARRAY_TASK_ID"] = "3"
        res = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=tmp_path, timeout=120)
        assert res.returncode == 0, f"{how}: {res.stdout[-2000:]}{res.stderr[-2000:]}"
        results[how] = json.loads((root / "binary_collision" / "binary_collision" / "stiff" / "result.json").read_text())
    assert results["yade-batch"]["young"] == 1e9
    assert results["yade-batch"]["final_positions"] == results["environment"]["final_positions"] \
        == results["slurm"]["final_positions"]
