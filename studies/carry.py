"""Unfinished runs carried in the repository, for machines whose run folders do not outlive a session.

A table line longer than a session finishes over several chunks, each resuming from the run
folder's last checkpoint (:mod:`studies.chunks`). Where ``$RUNS_ROOT`` is lost between sessions
(a new checkout on a fresh machine), so is that checkpoint, and the line starts again. With
``scripts/study-chunk ... --carry`` each line of a chunk that did not end and whose folder holds a
checkpoint is packed into the folder ``results/studies/<table>/carry/<description>/`` (commit it):
what the run needs to go on and what its analysis will read, and nothing else (:func:`members`):
``params.json``, ``checkpoint.json``, ``history.csv``, ``summary.json``, the checkpoint's YADE
state (xz-compressed: 4.9 MB of 2000 two-sphere clumps become 1.9) and the snapshots ``snap_*.npz``
taken so far, as they are (not their ``snap_*.yade`` states, which no analysis reads). A snapshot
never changes once written, so git stores each once however many sessions carry its line; a
session adds the new snapshots and the new state. ``carry.json`` names the line (its key: a
changed line is not carried on), the iteration, the history rows, the commit and every file's
SHA-256 as it was in the run folder (``checkpoint.json`` as stored: its scene state's paths made
repository-relative by :func:`shapes.records.portable`, since a resume reopens none of them).

Every call of the chunk driver first :func:`restore`\\ s the packs of its lines into their run
folders when the folder has no checkpoint as far on (a fresh machine), so the line resumes where the
last machine stopped: YADE's own resume from the same state file (:class:`yade_cases.runfolder.Run`).
A pack is removed when its line is collected. A run stopped in its preparation has no checkpoint
and is not carried (its partly compacted sample is keyed to the code, and a preparation is a small
part of a line: 5-25 min of 2000 particles' 1-6 h).
"""
from __future__ import annotations

import json
import lzma
import shutil
import tempfile
from pathlib import Path

from shapes import records

#: The run-folder files a pack holds besides the checkpoint's state and the snapshots' arrays.
FILES = ("params.json", "checkpoint.json", "history.csv", "summary.json")
#: The manifest of a pack.
MANIFEST = "carry.json"
#: The packs' folder in a study's results folder; the suffix of a compressed member.
FOLDER, XZ = "carry", ".xz"


def pack_path(out: Path, description: str) -> Path:
    """Where a line's pack lives: the folder ``<out>/carry/<description>`` (``out`` the study's results folder)."""
    return Path(out) / FOLDER / description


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


def _stored(name: str, state: str) -> str:
    """A member's file name in the pack: the YADE state compressed, the rest as they are."""
    return name + XZ if name == state else name


def _swap_in(dest: Path, fill) -> Path:
    """Fill a fresh folder beside ``dest`` (``fill(folder)``), then swap it in whole
    (:func:`shapes.records.replace_folder`); on an error the fresh folder goes and ``dest`` stays."""
    dest.parent.mkdir(parents=True, exist_ok=True)
    new = Path(tempfile.mkdtemp(dir=dest.parent, prefix=f".{dest.name}.carry-"))
    try:
        fill(new)
        return records.replace_folder(new, dest)
    except BaseException:
        shutil.rmtree(new, ignore_errors=True)
        raise


def pack(run_folder: Path, dest: Path, key: str) -> Path | None:
    """Pack the resumable state of ``run_folder`` into the folder ``dest`` (swapped in whole,
    replacing an older pack), with its manifest (``key``: the table line's
    :func:`studies.chunks.line_key`). Returns ``dest``, or None when the folder has no checkpoint
    (nothing to carry; an older pack stays)."""
    run_folder, dest = Path(run_folder), Path(dest)
    names = members(run_folder)
    if not names:
        return None
    ck = json.loads((run_folder / "checkpoint.json").read_text())
    manifest = {"key": key, "iter": ck["iter"], "n_rows": ck["n_rows"], "state_file": ck["state_file"],
                "git": records.git_commit(), "files": {n: records.sha256(run_folder / n) for n in names}}

    def fill(new):
        for n in names:
            if n == ck["state_file"]:
                (new / _stored(n, n)).write_bytes(lzma.compress((run_folder / n).read_bytes(), preset=6))
            elif n == "checkpoint.json":  # the scene's state names its files repository-relative (records.portable);
                records.write_json(new / n, records.portable(ck))  # a resume reopens none of them
                manifest["files"][n] = records.sha256(new / n)
            else:
                shutil.copyfile(run_folder / n, new / n)
        records.write_json(new / MANIFEST, manifest)
    return _swap_in(dest, fill)


def read_manifest(path: Path) -> dict:
    """The manifest of a pack (:data:`MANIFEST`).

    Raises
    ------
    ValueError
        The pack has no readable manifest (files left behind by hand, or by a pack deleted from
        git but not from the disk), naming the folder and the fix.
    """
    try:
        return json.loads((Path(path) / MANIFEST).read_text())
    except (OSError, ValueError) as err:
        raise ValueError(f"{records.portable_path(Path(path))}: a carried pack without a readable {MANIFEST} "
                         f"({type(err).__name__}); check it out again from git, or delete the folder (the line "
                         "then starts again)") from None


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
    file's SHA-256 was checked against the manifest.

    Raises
    ------
    ValueError
        A file's bytes differ from the manifest's SHA-256 (a damaged pack), naming it.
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

    def fill(new):
        for name, digest in manifest["files"].items():
            stored = path / _stored(name, manifest["state_file"])
            data = stored.read_bytes()
            (new / name).write_bytes(lzma.decompress(data) if stored.suffix == XZ else data)
            if records.sha256(new / name) != digest:
                raise ValueError(f"{stored}: differs from its SHA-256 in {path / MANIFEST}; the pack is damaged "
                                 "(check it out again, or delete it and the line starts again)")
    _swap_in(run_folder, fill)
    return "restored"


def drop(path: Path) -> None:
    """Remove a pack (its line was collected)."""
    shutil.rmtree(path, ignore_errors=True)
