"""Unfinished runs carried between machines (studies/carry.py, scripts/study-chunk --carry): a pack
holds what the resume and the analysis read, restores byte for byte into a fresh machine's run
folder, never over a folder as far on, never of a changed line, never from damaged bytes; the chunk
driver packs what it left unfinished, restores it first at the next call and drops the pack once the
line is collected."""
import json
import shutil

import pytest

from shapes.records import REPO
from studies import carry, chunks
from test_chunks import toy_study


def run_folder(root, iteration=500, status="interrupted by SIGTERM at iteration 500"):
    """A checkpointed, unfinished run folder: three snapshots, the checkpoint at the last one."""
    f = root / "a"
    f.mkdir(parents=True, exist_ok=True)
    (f / "params.json").write_text('{"n": 400}')
    (f / "history.csv").write_text("x,wall_seconds\n0.01,10\n0.02,20\n0.03,30\n")
    (f / "summary.json").write_text(json.dumps({"status": status}))
    for k in range(3):
        (f / f"snap_{k:03d}.npz").write_bytes(bytes([k]) * 1000)
        (f / f"snap_{k:03d}.yade").write_bytes(bytes([10 + k]) * 5000)
    (f / "checkpoint.json").write_text(json.dumps({"state_file": "snap_002.yade", "n_rows": 3, "iter": iteration,
                                                   "state": {"snap": 3, "sample": str(REPO / "runs" / "s.yade.gz")}}))
    (f / ".lock").write_text("")
    return f


def test_a_pack_holds_the_resume_and_the_analysis_inputs_and_restores_them_byte_for_byte(tmp_path):
    f = run_folder(tmp_path / "runs")
    before = {p.name: p.read_bytes() for p in f.iterdir() if p.name != ".lock"}
    dest = carry.pack(f, tmp_path / "out" / "carry" / "a", key="k1")
    assert carry.members(f) == ["params.json", "checkpoint.json", "history.csv", "summary.json", "snap_002.yade",
                                "snap_000.npz", "snap_001.npz", "snap_002.npz"]  # not the earlier states
    manifest = carry.read_manifest(dest)
    assert (manifest["key"], manifest["iter"], manifest["n_rows"]) == ("k1", 500, 3)
    assert sorted(p.name for p in dest.iterdir()) == sorted(["carry.json", "params.json", "checkpoint.json", "history.csv",
                                                            "summary.json", "snap_002.yade.xz", "snap_000.npz",
                                                            "snap_001.npz", "snap_002.npz"])  # the state compressed
    assert (dest / "snap_000.npz").read_bytes() == before["snap_000.npz"]  # a snapshot as it is: stored once by git
    shutil.rmtree(tmp_path / "runs")  # a fresh machine
    assert carry.restore(dest, f, "k1") == "restored"
    after = {p.name: p.read_bytes() for p in f.iterdir()}
    assert json.loads(after.pop("checkpoint.json"))["state"]["sample"] == "runs/s.yade.gz"  # no machine path
    assert after == {k: v for k, v in before.items() if k not in ("snap_000.yade", "snap_001.yade", "checkpoint.json")}
    assert carry.restore(dest, f, "k1") == "behind"  # as far on now: nothing done twice


def test_a_folder_as_far_on_a_finished_run_a_changed_line_and_a_held_folder_are_left(tmp_path):
    f = run_folder(tmp_path / "runs")
    dest = carry.pack(f, tmp_path / "a", key="k1")
    run_folder(tmp_path / "runs", iteration=900)  # this machine went on past the pack
    assert carry.restore(dest, f, "k1") == "behind"
    assert json.loads((f / "checkpoint.json").read_text())["iter"] == 900
    run_folder(tmp_path / "runs", iteration=100, status="done")  # ended here (not yet collected)
    assert carry.restore(dest, f, "k1") == "behind" and json.loads((f / "summary.json").read_text())["status"] == "done"
    run_folder(tmp_path / "runs", iteration=100)
    assert carry.restore(dest, f, "k2") == "stale"  # another version of the line
    import fcntl
    with open(f / ".lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        assert carry.restore(dest, f, "k1") == "in use"
    assert carry.restore(dest, f, "k1") == "restored"


def test_a_damaged_pack_is_refused_naming_the_member_and_the_folder_is_left(tmp_path):
    f = run_folder(tmp_path / "runs")
    dest = carry.pack(f, tmp_path / "a", key="k1")
    (dest / "snap_001.npz").write_bytes(b"x" + (dest / "snap_001.npz").read_bytes()[1:])  # one byte changed
    shutil.rmtree(f)
    f.mkdir()
    (f / "params.json").write_text("{}")  # a fresh start's folder, kept when the pack is refused
    with pytest.raises(ValueError, match="snap_001.npz: differs from its SHA-256"):
        carry.restore(dest, f, "k1")
    assert [p.name for p in f.iterdir()] == ["params.json"]
    assert not [p for p in f.parent.iterdir() if p.name.startswith(".")]  # no temporary folder left


def test_a_folder_without_a_checkpoint_is_not_packed_and_a_missing_state_is_named(tmp_path):
    f = run_folder(tmp_path)
    (f / "checkpoint.json").unlink()
    assert carry.pack(f, tmp_path / "pack", "k") is None and not (tmp_path / "pack").exists()
    f = run_folder(tmp_path)
    (f / "snap_002.yade").unlink()
    with pytest.raises(FileNotFoundError, match="names snap_002.yade, which is missing"):
        carry.pack(f, tmp_path / "pack", "k")


def test_the_chunk_carries_an_unfinished_line_to_a_fresh_machine_and_drops_the_pack_once_collected(
        tmp_path, monkeypatch, capsys):
    """First call: the stand-in batch leaves line a checkpointed at iteration 500; --carry packs it.
    The run folders are then lost (a fresh machine). Second call: before its batch runs, a's folder
    holds the carried checkpoint (the stand-in sees it and finishes the run); a is collected and its
    pack removed."""
    t, scene, runs_root, out = toy_study(tmp_path, monkeypatch, "description n strain sigma3\na 400 0.4 1.6e6\n")
    runs = runs_root / "scene" / "s"
    seen = []

    def fake_batch(cmd, env, stop_after, on_poll=None):
        f = runs / "a"
        seen.append(json.loads((f / "checkpoint.json").read_text())["iter"] if (f / "checkpoint.json").is_file() else None)
        if seen[-1] is None:
            run_folder(runs)
        else:
            (f / "summary.json").write_text(json.dumps({"status": "done"}))
            (f / "provenance.json").write_text("{}")
        return False

    monkeypatch.setattr(chunks, "run_batch", fake_batch)
    args = [str(t), str(scene), "--out", str(out), "--hours", "1", "--cores", "1", "--carry"]
    assert chunks.main(args) == 1  # not finished
    pack = out / "carry" / "a"
    assert pack.is_dir() and "a: carried to" in capsys.readouterr().out
    shutil.rmtree(runs_root)
    assert chunks.main(args[:-1] + ["--status"]) == 0  # priced from the pack (x = 0.03 of 0.4 in true strain), left
    assert "a (about 0 min, 6 % of its loading done)" in capsys.readouterr().out and not runs_root.exists()
    assert chunks.main(args) == 0
    assert seen == [None, 500]
    assert "a: carried pack <outside>/a restored (the run resumes from it)" in capsys.readouterr().out
    assert chunks.collected(out, chunks.launcher.table_lines(t)[0]) and not pack.exists()


def test_a_carried_line_prices_its_template_from_the_loading_it_has_run(tmp_path, monkeypatch):
    """Line b's template has no done line; its pack has run to x = 0.2 in 2 x the default's estimate
    of that much (preparation and loading to 0.2): b's template is priced at 2 x the default, and the
    other template, none of whose lines has run, gets no coefficient of its own; a pack of a changed
    line, or one short of BEGUN_SHARE of its loading, prices nothing."""
    RHOMBUS, CIRCLE = "results/clumps/library_2d/seed2_rhombus.npz", "results/clumps/library_2d/seed2_circular.npz"
    t, scene, runs_root, out = toy_study(tmp_path, monkeypatch, "description templates n strain sigma3\n"
                                         f"a '{RHOMBUS}' 400 0.4 1.6e6\nb '{CIRCLE}' 400 0.4 1.6e6\n")
    a, b = chunks.launcher.table_lines(t)
    expected = chunks.estimate_seconds(chunks.cut(b, 0.2), chunks.DEFAULT_COST)
    f = run_folder(tmp_path / "runs")
    (f / "history.csv").write_text(f"x,wall_seconds\n0.1,10\n0.15,20\n0.2,{2 * expected}\n")
    carry.pack(f, carry.pack_path(out, "b"), chunks.line_key(b))
    cost = chunks.status(t, out)[2]
    assert cost[CIRCLE]["loading"] == pytest.approx(2 * chunks.DEFAULT_COST["loading"])
    assert chunks.estimate_seconds(b, cost) == pytest.approx(2 * chunks.estimate_seconds(b, chunks.DEFAULT_COST))
    assert RHOMBUS not in cost  # nothing of a's template has run
    carry.pack(f, carry.pack_path(out, "b"), "another version of the line")
    assert CIRCLE not in chunks.status(t, out)[2]
    (f / "history.csv").write_text("x,wall_seconds\n0.01,10\n0.015,20\n0.02,30\n")  # 4 % of the true strain
    carry.pack(f, carry.pack_path(out, "b"), chunks.line_key(b))
    assert CIRCLE not in chunks.status(t, out)[2]


def test_a_pack_without_its_manifest_is_named_before_any_work(tmp_path, monkeypatch, capsys):
    """A pack deleted from git leaves its untracked snapshots on the disk: the chunk stops with exit 2
    naming the folder and the fix, and starts no batch."""
    t, scene, runs_root, out = toy_study(tmp_path, monkeypatch, "description n strain sigma3\na 400 0.4 1.6e6\n")
    (out / "carry" / "a").mkdir(parents=True)
    (out / "carry" / "a" / "snap_013.npz").write_bytes(b"left behind")
    monkeypatch.setattr(chunks, "run_batch", lambda *a, **k: pytest.fail("a batch was started"))
    with pytest.raises(SystemExit) as stop:
        chunks.main([str(t), str(scene), "--out", str(out), "--hours", "1", "--cores", "1", "--carry"])
    assert stop.value.code == 2
    err = capsys.readouterr().err
    assert "/a: a carried pack without a readable carry.json" in err and "delete the folder" in err
