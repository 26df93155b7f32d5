"""The convergence study and the stability suite in quick mode (slow: a few minutes of YADE)."""
import csv
import json
import os
import subprocess

import pytest

from conftest import REPO

pytestmark = [pytest.mark.yade, pytest.mark.slow]


def run(script, tmp_path):
    env = {**os.environ, "RUNS_ROOT": str(tmp_path / "runs"), "SAMPLES_ROOT": str(tmp_path / "samples"), "JOBS": "2"}
    return subprocess.run([str(REPO / "scripts" / script), "--quick", "--out", str(tmp_path / "out")], env=env,
                          capture_output=True, text=True, timeout=1800, cwd=tmp_path)


def test_stability_check_quick(tmp_path):
    res = run("stability-check", tmp_path)
    assert res.returncode == 0, res.stderr[-3000:]  # every case ended as expected
    rows = {r["case"]: r for r in csv.DictReader(open(tmp_path / "out" / "stability.csv"))}
    assert rows["stiffness_E_over_sigma_10"]["outcome"] == "refused" and "stiffness_ratio" in rows["stiffness_E_over_sigma_10"]["message"]
    assert rows["tiny_members_small_budget"]["outcome"] == "refused" and "max_steps" in rows["tiny_members_small_budget"]["message"]
    assert rows["loading_500x"]["outcome"] == "stopped" and "exceeds the limit" in rows["loading_500x"]["message"]
    # at E = 1e5 sigma the lateral wall lets go at the start of the loading (sigma_3 read 0, a 90-degree
    # "peak" before the servo guard): stopped, naming the limit
    assert rows["stiffness_E_over_sigma_1e5"]["outcome"] == "stopped" and "limit servo" in rows["stiffness_E_over_sigma_1e5"]["message"]
    for case in ("stiffness_E_over_sigma_1e4", "aspect_ratio_0.2", "tiny_members", "near_rigid_walls"):
        assert rows[case]["outcome"] == "stable" and float(rows[case]["energy_balance_error"]) < 0.01


def test_convergence_study_quick(tmp_path):
    res = run("convergence-study", tmp_path)
    assert res.returncode == 0, res.stderr[-3000:]
    rows = list(csv.DictReader(open(tmp_path / "out" / "error_vs_runtime.csv")))
    knobs = {r["knob"] for r in rows}
    assert knobs == {"time_step", "loading_rate", "damping", "spheres_per_clump", "sample_size", "precision"}
    assert {"knob", "setting", "output", "error", "error_std", "wall_seconds"} <= set(rows[0])
    for r in rows:
        if r["reference"] == "True" and r["output"] != "energy_balance_error":
            assert float(r["error"]) == 0.0  # the reference against itself
    energy = [float(r["value"]) for r in rows if r["output"] == "energy_balance_error" and r["value"] != "nan"]
    assert energy and max(energy) < 0.02  # the balance closes on every case that ran
    rec = json.loads((tmp_path / "out" / "recommended.json").read_text())
    assert set(rec) == knobs
    assert (tmp_path / "out" / "fig_error_vs_runtime.png").stat().st_size > 10_000
