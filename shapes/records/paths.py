"""Where things live: the repository, the run folders, the cached samples and the results.

One home for each root, so every stage and script agrees:

- :data:`REPO` -- the repository's root (the folder holding ``shapes/``);
- :func:`runs_root` -- the run folders, ``$RUNS_ROOT`` or else ``runs/`` in the repository
  (local bulk, never committed); :func:`table_runs` -- those of one table in one scene,
  ``<runs root>/<scene>/<table>/<description>``; :func:`in_use` -- whether a run folder's
  :data:`RUN_LOCK` is held by a process running it;
- :func:`samples_root` -- compacted samples shared between tables, ``$SAMPLES_ROOT`` or else
  ``samples/`` under the runs root;
- :data:`RESULTS` -- the committed results, ``results/`` in the repository.

:func:`portable` turns the absolute paths a record would hold into names that mean the same on
any machine (repository-relative, or relative to the runs root), so that committed records
never carry the location of the checkout that made them.
"""
from __future__ import annotations

import fcntl
import os
from pathlib import Path

__all__ = ["REPO", "RESULTS", "STUDIES", "runs_root", "table_runs", "table_logs", "samples_root", "collected_copy", "portable", "portable_path",
           "outside_of", "RUN_LOCK", "in_use"]

#: The repository's root.
REPO = Path(__file__).resolve().parents[2]
#: The committed results.
RESULTS = REPO / "results"
#: A study table's committed outputs, ``<STUDIES>/<table>/``, its collected runs' small files in
#: ``<STUDIES>/<table>/runs/<run>/`` (studies/chunks.py).
STUDIES = RESULTS / "studies"
#: The file in a run folder that the process running it holds locked (``fcntl.flock``, exclusive)
#: while it runs (yade_cases/runfolder.py); a second process on the folder is refused.
RUN_LOCK = ".lock"


def runs_root() -> Path:
    """The run folders' root: ``$RUNS_ROOT`` when set, else ``<repository>/runs``.

    Returns
    -------
    pathlib.Path
        Absolute path (resolved against the working folder when ``$RUNS_ROOT`` is relative).
    """
    return Path(os.environ.get("RUNS_ROOT") or REPO / "runs").resolve()


def table_runs(table: str | Path, scene: str | Path, root: str | Path | None = None) -> Path:
    """The folder holding a table's run folders in one scene, ``<root>/<scene>/<table>``; each run
    folder in it is named by its line's description.

    The scene is part of the path because a table's lines run in more than one scene (seed 2's
    paper table between walls and in the periodic cell): each scene's runs, checkpoints and logs
    stay apart, and a finished run of one is never resumed, or collected, as the other's.

    Parameters
    ----------
    table : str or pathlib.Path
        The table's file or stem (``yade_cases/tables/seed2_paper.table`` or ``seed2_paper``).
    scene : str or pathlib.Path
        The scene's file or name (``yade_cases/periodic_biaxial.py`` or ``periodic_biaxial``).
    root : str or pathlib.Path, optional
        The runs root; default :func:`runs_root`.

    Returns
    -------
    pathlib.Path
    """
    return (Path(root) if root is not None else runs_root()) / Path(scene).stem / Path(table).stem


def in_use(folder: str | Path) -> bool:
    """Whether a process holds the run folder's :data:`RUN_LOCK` now (it is running that run).

    Parameters
    ----------
    folder : str or pathlib.Path
        A run folder; one without the lock file (never run) is not in use.

    Returns
    -------
    bool
        True when an exclusive ``flock`` on the lock file is refused. The probe takes and at once
        releases the lock; it never creates the file.
    """
    try:
        fd = os.open(Path(folder) / RUN_LOCK, os.O_RDONLY)
    except FileNotFoundError:
        return False
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        return True
    finally:
        os.close(fd)  # closing releases a lock the probe took
    return False


def table_logs(table: str | Path, scene: str | Path, root: str | Path | None = None) -> Path:
    """The folder of a table's run logs in one scene, ``<root>/logs/<scene>/<table>``, where
    ``scripts/batch`` writes ``<description>.log`` (same arguments as :func:`table_runs`)."""
    return table_runs(table, scene, (Path(root) if root is not None else runs_root()) / "logs")


def collected_copy(path: str | Path) -> Path:
    """The committed copy of a run folder's file, ``results/studies/<study>/runs/<run>/<file>``
    for ``$RUNS_ROOT/<scene>/<table>/<run>/<file>`` (:func:`table_runs`), where it exists with the
    same bytes; else ``path``. The study is the table's stem, or ``<table>_<scene>`` for a table
    run in a second scene (studies/cluster.py). A record names a committed file where it can: a
    reader has it, and not the machine's run folders."""
    path = Path(path).resolve()
    try:
        scene, table, run, *rest = path.relative_to(runs_root()).parts
    except ValueError:
        return path
    if not rest or not path.is_file():
        return path
    for study in (table, f"{table}_{scene}"):
        copy = STUDIES / study / "runs" / run / Path(*rest)
        if copy.is_file() and copy.read_bytes() == path.read_bytes():
            return copy
    return path


def samples_root() -> Path:
    """The cached compacted samples' root: ``$SAMPLES_ROOT`` when set, else ``<runs root>/samples``.

    Returns
    -------
    pathlib.Path
        Absolute path.
    """
    env = os.environ.get("SAMPLES_ROOT")
    return Path(env).resolve() if env else runs_root() / "samples"


def _known_root(p: Path) -> str | None:
    """The portable name of ``p`` (resolved) under the samples, runs or repository root, or None."""
    for root, name in ((samples_root(), "$SAMPLES_ROOT"), (runs_root(), "$RUNS_ROOT"), (REPO, "")):
        if p.is_relative_to(root):
            rel = p.relative_to(root).as_posix()
            if root == REPO:
                return rel
            if root == REPO / "runs":
                name = "runs"
            return f"{name}/{rel}" if rel != "." else name
    return None


def portable_path(path: str | Path, outside: Path | None = None) -> str:
    """A path as a record should name it: relative to the repository (``results/...``,
    ``shapes/...``), else ``$SAMPLES_ROOT/...`` or ``$RUNS_ROOT/...`` (``runs/...`` when the runs
    root is the default one), else, for a file outside all of them (a temporary folder), its path
    relative to ``outside`` (default: its own folder) under ``<outside>/``.

    Parameters
    ----------
    path : str or pathlib.Path
        Absolute, or relative to the working folder.
    outside : pathlib.Path, optional
        The folder the names of paths outside every root are relative to.

    Returns
    -------
    str
        POSIX-style name, never absolute.
    """
    p = Path(path).resolve()
    known = _known_root(p)
    if known is not None:
        return known
    base = outside if outside is not None and p.is_relative_to(outside) else p.parent
    return f"<outside>/{p.relative_to(base).as_posix()}"


def _absolute_strings(obj):
    if isinstance(obj, Path) or (isinstance(obj, str) and os.path.isabs(obj)):
        yield Path(obj).resolve()
    elif isinstance(obj, dict):
        for k, v in obj.items():
            yield from _absolute_strings(k)
            yield from _absolute_strings(v)
    elif isinstance(obj, (list, tuple)):
        for v in obj:
            yield from _absolute_strings(v)


def outside_of(paths) -> Path | None:
    """The deepest folder holding every one of ``paths`` that lies outside the repository, runs and
    samples roots (None when none does): what :func:`portable` names such paths relative to."""
    loose = [Path(p).resolve() for p in paths if _known_root(Path(p).resolve()) is None]
    return Path(os.path.commonpath([str(p.parent) for p in loose])) if loose else None


def portable(obj, outside: Path | None = None):
    """``obj`` with every string that is an absolute path replaced by :func:`portable_path`
    (recursively through dicts, lists and tuples; dict keys too). Paths outside every root are
    named relative to the deepest folder that holds all of them, so that they stay distinct.

    Parameters
    ----------
    obj : str, pathlib.Path, dict, list, tuple or any other value
        A record, or part of one.
    outside : pathlib.Path, optional
        Folder for the paths outside every root (default: computed from ``obj``).

    Returns
    -------
    Same structure; other values are returned as they are.
    """
    if outside is None:
        outside = outside_of(_absolute_strings(obj))
    if isinstance(obj, Path) or (isinstance(obj, str) and os.path.isabs(obj)):
        return portable_path(obj, outside)
    if isinstance(obj, dict):
        return {portable(k, outside): portable(v, outside) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return type(obj)(portable(v, outside) for v in obj)
    return obj
