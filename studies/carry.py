"""Unfinished runs carried in the repository, for machines whose run folders do not outlive a session.

A table line longer than a session finishes over several chunks, each resuming from the run
folder's last checkpoint (:mod:`studies.chunks`). Where ``$RUNS_ROOT`` is lost between sessions
(a new checkout on a fresh machine), so is that checkpoint, and the line starts again. With
``scripts/study-chunk ... --carry`` each line of a chunk that did not end and whose folder holds a
checkpoint is packed into ``results/studies/<table>/carry/<description>.tar.xz`` (commit it):
what the run needs to go on and what its analysis will read, and nothing else (:func:`members`):
``params.json``, ``checkpoint.json``, ``history.csv``, ``summary.json``, the checkpoint's YADE
state and the snapshots ``snap_*.npz`` taken so far (not their ``snap_*.yade`` states, which no
analysis reads). ``carry.json`` inside names the line (its key: a changed line is not carried on),
the iteration, the history rows, the commit and every member's SHA-256.

Every call of the chunk driver first :func:`restore`\\ s the packs of its lines into their run
folders when the folder has no checkpoint as far on (a fresh machine), so the line resumes where the
last machine stopped: YADE's own resume from the same state file (:class:`yade_cases.runfolder.Run`).
A pack is removed when its line is collected. A run stopped in its preparation has no checkpoint
and is not carried (its partly compacted sample is keyed to the code, and a preparation is a small
part of a line: 5-15 min of 2000 particles' 1-6 h).
"""
from __future__ import annotations

import io
import json
import shutil
import tarfile
import tempfile
from pathlib import Path

from shapes import records

#: The run-folder files a pack holds besides the checkpoint's state and the snapshots' arrays.
FILES = ("params.json", "checkpoint.json", "history.csv", "summary.json")
#: The manifest inside a pack.
MANIFEST = "carry.json"
#: The packs' folder in a study's results folder, and their suffix.
FOLDER, SUFFIX = "carry", ".tar.xz"


def pack_path(out: Path, description: str) -> Path:
    """Where a line's pack lives: ``<out>/carry/<description>.tar.xz`` (``out`` the study's results folder)."""
    return Path(out) / FOLDER / f"{description}{SUFFIX}"


def members(run_folder: Path) -> list[str]:
    """The files of ``run_folder`` a pack holds (:data:`FILES` present, the checkpoint's state file,
    ``snap_*.npz``), names relative to the folder; [] when it has no checkpoint.

    Raises
    ------
    FileNotFoundError
        The checkpoint names a state file that is not there (a folder damaged by hand).
    """
    run_folder = Path(run_folder)
    ckpt = run_folder / "checkpoint.json"
    if not ckpt.is_file():
        return []
    state = json.loads(ckpt.read_text())["state_file"]
    if not (run_folder / state).is_file():
        raise FileNotFoundError(f"{run_folder}: checkpoint.json names {state}, which is missing; the run cannot be "
                                "carried (delete the folder, and the line starts again)")
    return ([n for n in FILES if (run_folder / n).is_file()] + [state]
            + sorted(p.name for p in run_folder.glob("snap_*.npz")))


def pack(run_folder: Path, dest: Path, key: str) -> Path | None:
    """Pack the resumable state of ``run_folder`` into ``dest`` (written atomically, replacing an older
    pack), with its manifest (``key``: the table line's :func:`studies.chunks.line_key`). Returns
    ``dest``, or None when the folder has no checkpoint (nothing to carry; an older pack stays)."""
    run_folder, dest = Path(run_folder), Path(dest)
    names = members(run_folder)
    if not names:
        return None
    ck = json.loads((run_folder / "checkpoint.json").read_text())
    manifest = {"key": key, "iter": ck["iter"], "n_rows": ck["n_rows"], "state_file": ck["state_file"],
                "git": records.git_commit(), "files": {n: records.sha256(run_folder / n) for n in names}}

    buf = io.BytesIO()
    with tarfile.open(fileobj=buf, mode="w:xz", preset=6) as tar:
        data = (json.dumps(manifest, indent=1) + "\n").encode()
        info = tarfile.TarInfo(MANIFEST)
        info.size = len(data)
        tar.addfile(info, io.BytesIO(data))
        for n in names:
            tar.add(run_folder / n, arcname=n, recursive=False)
    return records.write_bytes(dest, buf.getvalue())


def read_manifest(path: Path) -> dict:
    """The manifest of a pack (:data:`MANIFEST`)."""
    with tarfile.open(path, "r:xz") as tar:
        return json.loads(tar.extractfile(MANIFEST).read())


def _iteration(run_folder: Path) -> int:
    """The iteration of a run folder's checkpoint, -1 when it has none."""
    try:
        return int(json.loads((run_folder / "checkpoint.json").read_text())["iter"])
    except (OSError, ValueError, KeyError):
        return -1


def restore(path: Path, run_folder: Path, key: str) -> str:
    """Unpack the pack ``path`` into ``run_folder`` when the folder is behind it. Returns what was done:
    ``restored``; ``behind`` (the folder's checkpoint is as far on, or its run has ended: left as
    it is); ``stale`` (the pack is of another version of the line, ``key`` differs: left, named);
    ``in use`` (a run holds the folder). The folder is replaced whole (a run folder without a
    checkpoint holds only a preparation's start, which the resume does not need), after every
    member's SHA-256 was checked against the manifest.

    Raises
    ------
    ValueError
        A member's bytes differ from the manifest's SHA-256 (a damaged pack), naming it.
    """
    from studies.chunks import finished  # the one test of an ended run
    path, run_folder = Path(path), Path(run_folder)
    manifest = read_manifest(path)
    if manifest["key"] != key:
        return "stale"
    if run_folder.exists() and records.in_use(run_folder):
        return "in use"
    if finished(run_folder) or _iteration(run_folder) >= int(manifest["iter"]):
        return "behind"
    run_folder.parent.mkdir(parents=True, exist_ok=True)
    new = Path(tempfile.mkdtemp(dir=run_folder.parent, prefix=f".{run_folder.name}.carry-"))
    try:
        with tarfile.open(path, "r:xz") as tar:
            for name, digest in manifest["files"].items():
                if Path(name).name != name:
                    raise ValueError(f"{path}: member {name!r} is not a plain file name; the pack is damaged")
                (new / name).write_bytes(tar.extractfile(name).read())
                if records.sha256(new / name) != digest:
                    raise ValueError(f"{path}: {name} differs from its SHA-256 in {MANIFEST}; the pack is damaged "
                                     "(check it out again, or delete it and the line starts again)")
        records.replace_folder(new, run_folder)
    except BaseException:
        shutil.rmtree(new, ignore_errors=True)
        raise
    return "restored"
