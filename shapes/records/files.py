"""Result files: written atomically, each folder with the provenance of what made it.

Every output goes through :func:`write_text` (temporary file in the same folder, then
``os.replace``), so an interrupted run never leaves a half-written file. :func:`provenance` records
the inputs and the code with their hashes, the parameters, the package versions, the thread count
and the git commit, every path in it repository-relative (:func:`shapes.records.paths.portable`).
"""
from __future__ import annotations

import csv
import fnmatch
import hashlib
import io
import json
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import uuid
from contextlib import contextmanager
from datetime import datetime, timezone
from pathlib import Path

import numpy as np

from .paths import REPO, outside_of, portable


def _atomic(path: str | Path, write) -> Path:
    """Call ``write(tmp)`` on a temporary file beside ``path``, then move it into place."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    try:
        write(tmp)
        os.chmod(tmp, 0o666 & ~umask())  # mkstemp makes 0600; outputs follow the user's umask
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def umask() -> int:
    """The process's umask (read without changing it for good)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def write_bytes(path: str | Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically (creating the folder)."""
    return _atomic(path, lambda tmp: Path(tmp).write_bytes(data))


def write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` to ``path`` atomically (creating the folder)."""
    return write_bytes(path, text.encode("utf-8"))


def _plain(o):
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, Path):
        return str(o)
    raise TypeError(f"not JSON-serialisable: {type(o).__name__}")


def write_json(path: str | Path, obj) -> Path:
    """Write ``obj`` as indented JSON, atomically (numpy values become plain numbers)."""
    return write_text(path, json.dumps(obj, indent=1, default=_plain) + "\n")


def write_csv(path: str | Path, rows: list[dict], columns: list[str] | None = None) -> Path:
    """Write rows of dicts as CSV (floats with 10 significant digits), atomically."""
    columns = columns or (list(rows[0]) if rows else [])
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(columns)
    for r in rows:
        w.writerow([f"{v:.10g}" if isinstance(v, float) else v for v in (r.get(c, "") for c in columns)])
    return write_text(path, buf.getvalue())


def write_figure(path: str | Path, fig, made_by: str) -> Path:
    """Save a matplotlib figure atomically, with the command that made it in the PNG metadata (its
    absolute paths named as records name them, :func:`shapes.records.paths.portable_path`)."""
    import matplotlib.pyplot as plt
    from .paths import portable_path
    def word(w):  # a path, or the value of --option=/a/path
        key, eq, value = w.rpartition("=") if "=" in w and not os.path.isabs(w) else ("", "", w)
        return key + eq + (portable_path(value) if os.path.isabs(value) else value)
    made_by = " ".join(word(w) for w in made_by.split(" "))
    try:
        return _atomic(path, lambda tmp: fig.savefig(tmp, format=Path(path).suffix[1:], dpi=130,
                                                     metadata={"Software": made_by}))
    finally:
        plt.close(fig)


def sha256(path: str | Path) -> str:
    """SHA-256 of a file's bytes."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def sha256_text(text: str) -> str:
    """SHA-256 of a string (for inputs given as parameters rather than files)."""
    return hashlib.sha256(text.encode()).hexdigest()


def git_commit() -> dict[str, object]:
    """The repository's commit and whether the tracked files outside ``results/`` had uncommitted
    changes (outputs being regenerated do not make the code dirty)."""
    def run(*args):
        return subprocess.run(["git", "-C", str(REPO), *args], capture_output=True, text=True, check=False)
    head = run("rev-parse", "HEAD")
    if head.returncode != 0:
        return {"commit": None, "dirty": None}
    return {"commit": head.stdout.strip(), "dirty": bool(run("status", "--porcelain", "--untracked-files=no", "--", ".", ":!results").stdout.strip())}


def _versions() -> dict[str, str]:
    out = {"python": platform.python_version()}
    for name in ("numpy", "scipy", "matplotlib", "sklearn", "cv2", "contourpy"):
        mod = sys.modules.get(name)
        if mod is not None:
            out[name] = getattr(mod, "__version__", "?")
    return out


def code_files() -> dict[str, str]:
    """The repository's Python files this process has imported, with their SHA-256.

    Returns
    -------
    dict
        Repository-relative path -> SHA-256 hex digest, sorted by path.
    """
    out = {}
    for mod in list(sys.modules.values()):
        f = getattr(mod, "__file__", None)
        if f and Path(f).suffix == ".py" and Path(f).resolve().is_relative_to(REPO) and Path(f).is_file():
            rel = Path(f).resolve().relative_to(REPO)
            if not rel.parts[0].startswith("."):  # not a virtual environment inside the checkout
                out[rel.as_posix()] = sha256(f)
    return dict(sorted(out.items()))


def provenance(inputs, parameters: dict, command: list[str] | None = None) -> dict:
    """Provenance record of an output folder.

    Parameters
    ----------
    inputs : iterable of str or pathlib.Path
        Input files (those that are not files are left out).
    parameters : dict
        The parameters the outputs depend on (JSON-serialisable).
    command : list of str, optional
        The command's words; default ``sys.argv``.

    Returns
    -------
    dict
        ``command``, ``inputs`` (path -> SHA-256), ``code`` (the repository's imported modules and
        the command's script -> SHA-256), ``parameters``, ``versions``, ``threads``, ``git``,
        ``host``, ``utc``; every path in it is portable (repository-relative, or relative to the
        runs root: :func:`shapes.records.paths.portable`).
    """
    command = list(command if command is not None else sys.argv)
    code = code_files()
    if command and Path(command[0]).is_file() and Path(command[0]).resolve().is_relative_to(REPO):
        code[Path(command[0]).resolve().relative_to(REPO).as_posix()] = sha256(command[0])
    hashed = {str(Path(p).resolve()): sha256(p) for p in inputs if Path(p).is_file()}
    named = portable({"command": command, "inputs": hashed, "parameters": parameters}, outside_of(hashed))
    return {
        "command": named["command"],
        "inputs": named["inputs"],
        "code": dict(sorted(code.items())),
        "parameters": named["parameters"],
        "versions": _versions(),
        "threads": {k: os.environ.get(k) for k in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS")} | {"cpus": os.cpu_count()},
        "git": git_commit(),
        "host": platform.node(),
        "utc": datetime.now(timezone.utc).isoformat(timespec="seconds"),
    }


# ---- one folder, one run ------------------------------------------------------------------------

MANIFEST = "manifest.json"


class MixedOutputs(RuntimeError):
    """A file in an output folder that the folder's manifest does not vouch for."""


class OutputFolderError(ValueError):
    """An ``--out`` folder that a command may not replace (names it and the fix)."""


def check_out_folder(out: str | Path, own=(), inputs=()) -> Path:
    """``out`` if a command may replace it whole: absent, or a folder holding only what such a run
    makes (the files its ``manifest.json`` lists, or names matching the ``own`` patterns, e.g.
    ``"*.npz"``, for a folder made before manifests), and none of the ``inputs``. Call it before
    any work.

    Raises
    ------
    OutputFolderError
        When ``out`` is a file, is or holds an input, or holds anything else (a user's folder is
        never wiped).
    """
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise OutputFolderError(f"--out {out} is a file; give a folder (it is created, or replaced whole)")
    for i in map(Path, inputs):
        if i.exists() and (i.resolve() == out.resolve() or out.resolve() in i.resolve().parents):
            raise OutputFolderError(f"--out {out} holds the input {i} (the folder is replaced whole); give another folder")
    if not out.is_dir():
        return out
    listed = {MANIFEST}
    if (out / MANIFEST).is_file():
        try:
            listed |= set(json.loads((out / MANIFEST).read_text()).get("files", {}))
        except (ValueError, AttributeError):
            pass
    for p in sorted(out.rglob("*")):
        rel = p.relative_to(out)
        mine = str(rel) in listed or (p.is_dir() and any(f.startswith(f"{rel}/") for f in listed)) or (
            len(rel.parts) == 1 and any(fnmatch.fnmatch(rel.name, pat) for pat in own))
        if not mine:
            raise OutputFolderError(f"--out {out} holds {rel}, which this command did not make, and the folder is "
                                    f"replaced whole; give a folder of its own (new or empty)")
    return out


@contextmanager
def swapped_folder(out: str | Path, inputs=(), parameters: dict | None = None, own=()):
    """Write a command's outputs into a fresh folder beside ``out``, swapped in whole on success.

    Yields the fresh folder (``.<out>.new-XXXX`` beside ``out``). When the block ends normally, a
    ``manifest.json`` (run id, command, inputs' SHA-256, every file's SHA-256) is written there and
    the folder replaces ``out`` (the old one is removed); when it raises, the fresh folder is
    removed and ``out`` is left as it was (so an all-failed run that raises never replaces a good
    output). Files of an older run can therefore never sit beside this run's.

    Raises
    ------
    OutputFolderError
        Before anything is written, when ``out`` may not be replaced (:func:`check_out_folder`).
    """
    out = check_out_folder(out, own, inputs)
    out.parent.mkdir(parents=True, exist_ok=True)
    new = Path(tempfile.mkdtemp(dir=out.parent, prefix=f".{out.name}.new-"))
    try:
        yield new
        files = {str(p.relative_to(new)): sha256(p) for p in sorted(new.rglob("*")) if p.is_file()}
        write_json(new / MANIFEST, {"run": uuid.uuid4().hex, **provenance(inputs, parameters or {}), "files": files})
        replace_folder(new, out)
    except BaseException:
        shutil.rmtree(new, ignore_errors=True)
        raise


def replace_folder(new: str | Path, out: str | Path) -> Path:
    """Move the folder ``new`` (beside ``out``, made by ``tempfile.mkdtemp``) to ``out``, replacing
    whatever was there whole: the old folder is moved aside first and removed only after the swap, so
    ``out`` is at each moment the old folder or the new one, never a mix."""
    new, out = Path(new), Path(out)
    os.chmod(new, 0o777 & ~umask())  # mkdtemp makes 0700
    old = None
    if out.exists():
        old = Path(tempfile.mkdtemp(dir=out.parent, prefix=f".{out.name}.old-"))
        os.replace(out, old / out.name)
    os.replace(new, out)
    if old is not None:
        shutil.rmtree(old)
    return out


def check_same_run(folder: str | Path, names) -> dict:
    """The manifest of ``folder`` after checking that each of ``names`` (files in it) is the one
    its run wrote (same SHA-256); a folder without a manifest (made before manifests) passes.

    Raises
    ------
    MixedOutputs
        Naming the file and the fix, when a file is missing from the manifest or was changed since.
    """
    folder = Path(folder)
    if not (folder / MANIFEST).is_file():
        return {}
    manifest = json.loads((folder / MANIFEST).read_text())
    for name in names:
        want = manifest.get("files", {}).get(str(name))
        if want is None or not (folder / name).is_file() or sha256(folder / name) != want:
            raise MixedOutputs(f"{folder / name} is not the file of the run recorded in {folder / MANIFEST} "
                               f"(missing, or from another run); rerun the command that makes {folder}")
    return manifest


def report_failures(path: str | Path, failures: list[dict], command: str) -> int:
    """List a batch's failures (dicts with ``item`` and ``reason``) on stderr and in ``path``
    (``failures.csv``; header only when none failed, so no earlier run's list survives).
    Returns their number."""
    for f in failures:
        print(f"{command}: failed: {f['item']}: {f['reason']}", file=sys.stderr)
    write_csv(path, failures, ["item", "reason"])
    return len(failures)
