"""The protocol every scene shares (yade_cases/scene.py): parameters refused before any work, a
description that disagrees with its line refused, SIGTERM/SIGINT stop with a checkpoint that a
rerun resumes, and one process per run folder."""
import csv
import json
import os
import signal
import subprocess
import time

import pytest

from conftest import REPO
from yade_cases import launcher

pytestmark = pytest.mark.yade
SCENES = {"biaxial": "biaxial.py", "direct_shear": "direct_shear.py"}


def line(tmp_path, header, row):
    table = tmp_path / "case.table"
    table.write_text(f"{header}\n{row}\n")
    return table


def run(tmp_path, scene, table, timeout=600):
    env = {"RUNS_ROOT": str(tmp_path / "runs"), "SAMPLES_ROOT": str(tmp_path / "samples"), "YADE_BATCH": f"{table}:2"}
    return launcher.run(REPO / "yade_cases" / SCENES[scene], threads=1, timeout=timeout, cwd=tmp_path, env=env)


@pytest.mark.parametrize("scene, header, row, words", [
    ("biaxial", "description mu", "bad -1", "mu = -1.0: must be a float >= 0 and <= 10"),
    ("biaxial", "description n", "bad 1", "n = 1: must be a int >= 16"),
    ("biaxial", "description strain", "bad 1.5", "strain = 1.5: must be a float > 0 and <= 0.6"),
    ("biaxial", "description sigma_n", "bad 1e5", "unknown parameter(s) ['sigma_n']"),
    ("biaxial", "description sigma3", "bad __import__('os').getpid()", "not a literal"),
    ("biaxial", "description templates sigma3", "rhombus_1600kPa 'spheres' 1.6e6", "names the shape 'rhombus'"),
    ("biaxial", "description templates", "bad 'no/such/library.npz'", "no such clump library file"),
    ("direct_shear", "description displacement", "bad 0.9", "displacement = 0.9: must be a float > 0 and <= 0.5"),
    ("direct_shear", "description sigma_n", "spheres_100kPa 2e5", "says 100kPa"),
    ("direct_shear", "description dim", "bad 2", "unknown parameter(s) ['dim']"),
])
def test_a_bad_parameter_is_refused_before_anything_is_written(tmp_path, scene, header, row, words):
    res = run(tmp_path, scene, line(tmp_path, header, row), timeout=120)
    assert res.returncode == 2, res.stdout[-2000:] + res.stderr[-2000:]
    assert words in res.stderr and "refused before any work" in res.stderr
    assert not (tmp_path / "runs").exists()  # no run folder, nothing a resume could take for valid


def start(tmp_path, row: str):
    """Start a biaxial run of one table line (description templates dim n strain snapshots
    history_every) in the background: the process, its command and environment, its run folder."""
    table = line(tmp_path, "description templates dim n strain snapshots history_every", row)
    env = {**os.environ, "RUNS_ROOT": str(tmp_path / "runs"), "SAMPLES_ROOT": str(tmp_path / "samples"),
           "YADE_BATCH": f"{table}:2", "PYTHONPATH": str(REPO)}
    cmd = launcher.yade_command(REPO / "yade_cases" / "biaxial.py")
    proc = subprocess.Popen(cmd, cwd=tmp_path, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    return proc, cmd, env, tmp_path / "runs" / "biaxial" / "case" / row.split()[0]


def test_ctrl_c_stops_at_a_checkpoint_a_rerun_resumes_and_a_second_process_is_refused(tmp_path):
    """SIGINT (Ctrl-C; SIGTERM takes the same handler) while loading."""
    first, cmd, env, folder = start(tmp_path, "long 'spheres' 2 150 0.3 6 100")
    deadline = time.time() + 300
    while not (folder / "params.json").is_file() and time.time() < deadline:  # the folder's lock is held
        time.sleep(0.1)
    second = subprocess.run(cmd, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=120)
    assert second.returncode == 5 and "in use by another process" in second.stdout
    # The signal goes as soon as loading has started (its first checkpoint): sent after the second
    # process's refusal, which takes a YADE start-up, it once came after the whole loading (CI, stop 22).
    while not (folder / "checkpoint.json").is_file() and time.time() < deadline:
        time.sleep(0.02)
    assert first.poll() is None, "the run ended before it could be interrupted"
    first.send_signal(signal.SIGINT)
    out, _ = first.communicate(timeout=120)
    assert first.returncode == 130, out[-2000:]
    s = json.loads((folder / "summary.json").read_text())
    ck = json.loads((folder / "checkpoint.json").read_text())
    assert s["status"].startswith("interrupted by SIGINT") and ck["state_file"] == "interrupted.yade"
    saved = json.loads((folder / "params.json").read_text())  # a folder saved before a parameter was added:
    del saved["rotational_inertia"]  # the parameter at its default is no difference (runfolder.with_defaults)
    (folder / "params.json").write_text(json.dumps(saved))
    again = subprocess.run(cmd, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=600)
    assert again.returncode == 0 and "resumed from interrupted.yade" in again.stdout, again.stdout[-2000:]
    done = json.loads((folder / "summary.json").read_text())
    assert done["status"] == "done" and done["peak_friction_deg"] > 15
    wall = [float(r["wall_seconds"]) for r in csv.DictReader(open(folder / "history.csv"))]
    assert all(b >= a for a, b in zip(wall, wall[1:]))  # the resumed run's time goes on from the checkpoint's
    saved = json.loads((folder / "params.json").read_text())
    saved.pop("rotational_inertia", None)
    (folder / "params.json").write_text(json.dumps(saved))
    rerun = subprocess.run(cmd, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)
    assert rerun.returncode == 0 and "already done" in rerun.stdout, rerun.stdout[-2000:]
    saved["rotational_inertia"] = 0.5  # a real difference is still one
    (folder / "params.json").write_text(json.dumps(saved))
    refused = subprocess.run(cmd, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)
    assert refused.returncode != 0 and "rotational_inertia" in refused.stdout + refused.stderr


def test_a_signal_during_the_preparation_saves_it_and_a_rerun_goes_on_from_there(tmp_path):
    """A signal during the compaction writes no checkpoint of the run (it would hold no sample: its
    resume once failed with KeyError 'sample') but saves the partly compacted scene beside the
    sample cache; the rerun goes on from its iteration (a 33-min preparation was once at stake)."""
    first, cmd, env, folder = start(tmp_path, "prep 'spheres' 2 400 0.005 1 100")
    # The signal goes at the preparation's first progress line (its signal handlers are set by
    # then); sent a fixed second after params.json, it once came after the preparation (CI, 2026-12).
    seen = []
    for text in first.stdout:
        seen.append(text)
        if "preparation: iter" in text:
            break
    assert first.poll() is None, "the run ended before its preparation could be interrupted: " + "".join(seen)[-2000:]
    first.send_signal(signal.SIGTERM)
    out, _ = first.communicate(timeout=120)
    out = "".join(seen) + out
    assert first.returncode == 130 and "the partly compacted sample saved" in out, out[-2000:]
    interrupted = json.loads((folder / "summary.json").read_text())
    assert interrupted["status"].startswith("interrupted by SIGTERM during the preparation")
    stopped_at = interrupted["prep_saved_at"]  # what studies.chunks reads
    assert interrupted["status"].endswith(f"at iteration {stopped_at}")
    assert not (folder / "checkpoint.json").exists()
    partial = list((tmp_path / "samples").glob("biaxial-*.partial.yade.gz"))
    assert len(partial) == 1 and len(list((tmp_path / "samples").glob("biaxial-*.partial.json"))) == 1
    again = subprocess.run(cmd, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=900)
    assert again.returncode == 0, again.stdout[-2000:]
    assert f"goes on with the preparation saved in {partial[0]} at iteration {stopped_at}" in again.stdout
    assert json.loads((folder / "summary.json").read_text())["status"] == "done"
    meta = [json.loads(p.read_text()) for p in (tmp_path / "samples").glob("biaxial-*.json")]
    assert len(meta) == 1 and meta[0]["sample"]["prep_iterations"] > stopped_at  # the iterations go on
    assert not list((tmp_path / "samples").glob("*.partial.*"))  # used, then removed
