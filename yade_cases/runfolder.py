"""The run folder of one test (inside YADE): parameters, history, snapshots, checkpoints, resume,
progress lines, summary and provenance, a lock, and a clean stop on SIGINT/SIGTERM.

Files: ``params.json`` (the parameters and what the run is: scene, kind, confining stress in Pa,
shape, seed); ``history.csv`` (one row per :meth:`Run.record`); at each :meth:`Run.snapshot`
``snap_XXX.npz`` (:func:`yade_cases.export.snapshot`), ``snap_XXX.yade`` (the YADE state) and
``checkpoint.json`` (the scene's ``state`` dict and the history length then); at the end
``summary.json`` (``status`` first, then the same self-description) and ``provenance.json``.

A run whose folder holds a checkpoint resumes from it (the parameters must equal those in
``params.json``, or ask only for a longer loading); a run whose ``summary.json`` says ``done``
exits at once, unless its line now asks for a longer loading (:func:`extends`): then it continues
from its final state. An extended run's provenance records what it was extended from. A line with a
``continues`` column (another table of the same scene) does so from that table's finished run of its
description: a first start copies that run folder (:func:`take_over`), which stays as it was. A second
process on the same folder is refused while the first holds ``.lock``.
"""
from __future__ import annotations

import csv
import fcntl
import json
import math
import os
import shutil
import signal
import sys
import time
from pathlib import Path

from yade import O

from shapes import records
from yade_cases import export, table

__all__ = ["Run", "run_dir", "plain_numbers", "save_state", "stop_after_step", "extends", "INTERRUPT", "EXIT",
           "LOADING_END", "EXTEND_FREE"]

#: Environment variable that makes a run exit after its N-th checkpoint, as if it were killed
#: (the resume test uses it).
INTERRUPT = "YADE_CASES_INTERRUPT_AFTER"
#: The parameters that end a loading (biaxial axial strain, direct-shear displacement over L).
LOADING_END = ("strain", "displacement")
#: What else a longer loading may change: the number of snapshots, and the critical-state
#: criterion's window (it judges the history, which the analysis judges again; the 40 % size
#: series ran under the 5 % window of an earlier criterion).
EXTEND_FREE = ("snapshots", "critical_span")


def extends(old: dict, new: dict) -> bool:
    """Whether the parameters ``new`` continue a finished run of ``old``: they differ only in the
    loading's end (:data:`LOADING_END`), larger, and in :data:`EXTEND_FREE`. The run then goes on
    from its final state (the same sample, a paired longer test); its snapshots keep being taken
    every target / snapshots of the new parameters."""
    diff = {k for k in set(old) | set(new) if old.get(k) != new.get(k)}
    ends = diff & set(LOADING_END)
    return bool(ends) and diff <= ends | set(EXTEND_FREE) and all(
        isinstance(old.get(k), (int, float)) and isinstance(new.get(k), (int, float)) and new[k] > old[k] for k in ends)


def with_defaults(old: dict, defaults: dict | None) -> dict:
    """A run folder's saved parameters ``old`` with each parameter it predates at its default: a
    parameter added to a scene later (its default what the scene did before) is no difference, so
    its run folders still resume and still count as done. ``old`` itself when empty (no run)."""
    if not old or not defaults:
        return old
    plain = json.loads(json.dumps(defaults, default=records._plain))
    return {**{k: v for k, v in plain.items() if k not in old}, **old}


def take_over(out: Path, params: dict, scene: str, label: str, defaults: dict | None = None) -> None:
    """Start the run folder ``out`` of a line with a ``continues`` column from the finished run of
    the same description in that table (same scene): a copy of its folder (its ``.lock`` and the
    analysis' files left out), made beside ``out`` and renamed into place, so the source is never
    touched and a stopped copy never looks like a run. Nothing is copied when ``out`` is already
    started, the line continues nothing, or the source is not there (not run on this machine: the
    line then runs whole, from the same seeded sample, and says so).

    Raises SystemExit, before any copy, when the source is not a finished run or the line asks more
    than a longer loading of it."""
    source_table = params.get("continues")
    if not source_table or (out / "params.json").is_file():
        return
    src = records.table_runs(source_table, scene) / params["description"]
    if not (src / "params.json").is_file():
        print(f"[{label}] continues {source_table}'s run {params['description']}, which is not in {src}: "
              "runs whole, from the same sample", flush=True)
        return
    summary = json.loads((src / "summary.json").read_text()) if (src / "summary.json").is_file() else {}
    if summary.get("status") != "done" or not (src / "checkpoint.json").is_file():
        raise SystemExit(f"{out}: continues {src}, which is not a finished run (status {summary.get('status')!r}); "
                         "finish its own line first, or leave the continues column out")
    old = with_defaults(json.loads((src / "params.json").read_text()), defaults)
    as_line = {**old, "table": params["table"], "continues": source_table}
    new = json.loads(json.dumps(params, default=records._plain))
    if not extends(as_line, new):
        diff = sorted(k for k in set(as_line) | set(new) if as_line.get(k) != new.get(k) and k not in EXTEND_FREE
                      and not (k in LOADING_END and extends({k: as_line.get(k)}, {k: new.get(k)})))
        raise SystemExit(f"{out}: continues {src}, but its parameters {diff} differ from that run's in more than a longer "
                         f"loading ({' or '.join(LOADING_END)} larger; {', '.join(EXTEND_FREE)} free)")
    tmp = out.parent / f".{out.name}.copy-{os.getpid()}"
    shutil.rmtree(tmp, ignore_errors=True)
    shutil.copytree(src, tmp, ignore=shutil.ignore_patterns(records.RUN_LOCK, "analysis.*"))
    try:
        tmp.rename(out)  # fails if another process took it over first, or out holds files
    except OSError:
        shutil.rmtree(tmp, ignore_errors=True)
        if not (out / "params.json").is_file():
            raise
        return
    print(f"[{label}] took over the finished run {src} to continue it", flush=True)


#: Exit statuses: done, a parameter refused before any work, stopped by a guard, refused by a
#: physical limit (stiffness, steps), the folder locked by another process, stopped by a signal.
EXIT = {"done": 0, "bad_parameter": 2, "stopped": 3, "refused": 4, "locked": table.BUSY, "interrupted": 130,
        "killed_for_test": 75}


#: Suffix of the checkpoints' YADE states: YADE's binary archive, uncompressed. Measured on the
#: 282-sphere direct-shear benchmark sample (303 bodies, 581 contacts): 86 ms and 267 kB a save,
#: against 200 ms and 152 kB as ``.yade.gz``; ten checkpoints a run made the compressed form cost
#: about 5 % of a small run.
STATE = ".yade"


def run_dir(params: dict, scene: str) -> Path:
    """The run folder of a table line in a scene (its name, e.g. ``biaxial``): the runs root
    (``$RUNS_ROOT``, default ``runs/`` of the repository) / scene / table stem / description
    (:func:`shapes.records.table_runs`)."""
    return records.table_runs(params["table"], scene) / params["description"]


def save_state(path) -> Path:
    """Save the whole YADE scene (``O.save``; the suffix picks the format) atomically, under a name unique to this
    process, so that tasks sharing a cache never write through one temporary file."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp{''.join(path.suffixes)}")
    O.save(str(tmp))
    os.replace(tmp, path)
    return path


def stop_after_step() -> None:
    """Stop the running loop at the end of a whole step, from any thread.

    ``O.pause()`` only lowers YADE's loop flag: ``O.running`` reads False at once while the
    worker thread is still inside its step (measured: the iteration count moves on after it), so
    a state saved then (a checkpoint after a signal, the prepared sample) can be half a step, and
    that step's own snapshot can land after the signal's checkpoint (seen: a rerun resumed from
    ``snap_002`` although the signal's checkpoint had been written). YADE's own stop at
    ``stopAtIter`` ends the loop only after the step that reaches it, so ``O.running`` turns
    False when the state is whole. From a signal handler the worker may count a step between
    reading ``O.iter`` and setting the stop; the stop is set again until it lies ahead of the count.
    """
    while True:
        stop = O.iter + 1
        O.stopAtIter = stop
        if O.iter < stop:
            return


def plain_numbers(v):
    """Plain Python values of a row or summary: YADE's high-precision builds return mpmath numbers."""
    if isinstance(v, (str, bool, int, float, type(None))):
        return v
    if isinstance(v, (list, tuple)):
        return [plain_numbers(x) for x in v]
    if isinstance(v, dict):
        return {k: plain_numbers(x) for k, x in v.items()}
    return float(v)


def _read_rows(path: Path) -> list[dict]:
    def num(v):
        try:
            return float(v)
        except ValueError:
            return v
    with open(path, newline="") as f:
        return [{k: num(v) for k, v in row.items()} for row in csv.DictReader(f)]


class Run:
    """The run folder of one test, and what the scene must keep across a restart.

    ``identity``: what the run is (:func:`yade_cases.params.record`), written into ``params.json``
    and ``summary.json``. ``stage``/``strain``/``target`` feed the progress line printed every
    ``every`` seconds. ``defaults``: each parameter's default, for the run folders saved before a
    parameter was added (:func:`with_defaults`).
    """

    def __init__(self, name: str, params: dict, out, identity: dict, every: float = 5.0, defaults: dict | None = None):
        self.name, self.P, self.out, self.every, self.identity = name, params, Path(out), every, identity
        self.state: dict = {"snap": 0}
        self.rows: list[dict] = []
        self.t0, self.last_print, self.exit_code = time.time(), 0.0, 0
        self.eta_from = None  # (stage, time, fraction done) at this process's first history row of the stage
        self.resumed, self.stop_signal, self.finished = False, None, False
        self.git = records.git_commit()  # the code this run starts with (provenance)
        self.out.parent.mkdir(parents=True, exist_ok=True)
        take_over(self.out, {**params, **identity}, name, self.label, defaults)
        self.source = None
        self.out.mkdir(exist_ok=True)
        self._lock = open(self.out / records.RUN_LOCK, "w")
        try:
            fcntl.flock(self._lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            print(f"[{self.label}] {self.out} is in use by another process (its .lock is held); "
                  "wait for it or use another description", flush=True)
            sys.exit(EXIT["locked"])
        summary, ckpt, saved = self.out / "summary.json", self.out / "checkpoint.json", self.out / "params.json"
        plain = json.loads(json.dumps({**params, **identity}, default=records._plain))
        old = with_defaults(json.loads(saved.read_text()) if saved.is_file() else {}, defaults)
        if old and params.get("continues") and old.get("table") == params["continues"]:
            self.source = old["table"]  # a copied run not yet extended: its table is the one it continues
            old = {**old, "table": params["table"], "continues": params["continues"]}
        diff = sorted(k for k in set(old) | set(plain) if old.get(k) != plain.get(k)) if old else []
        done = summary.is_file() and json.loads(summary.read_text()).get("status") == "done"
        longer = extends(old, plain)
        if done and not diff:
            print(f"[{self.label}] already done: {summary}", flush=True)
            sys.exit(0)
        if done and not longer:
            raise SystemExit(f"{self.out}: holds a finished run whose parameters {diff} differ from this line's "
                             f"(see {saved}); a finished run is continued only to a longer loading ({' or '.join(LOADING_END)} "
                             f"larger; {', '.join(EXTEND_FREE)} free); use another description or delete the folder")
        if ckpt.is_file():
            if diff and not longer:
                raise SystemExit(f"{self.out}: cannot resume, parameters {diff} differ from {saved} (only a longer "
                                 f"loading may: {' or '.join(LOADING_END)} larger, {', '.join(EXTEND_FREE)} free); "
                                 "use another description or delete the folder")
            ck = json.loads(ckpt.read_text())
            rows = _read_rows(self.out / "history.csv")
            if done and ck["n_rows"] != len(rows):
                raise SystemExit(f"{self.out}: its last checkpoint ({ck['state_file']}, history row {ck['n_rows']} of "
                                 f"{len(rows)}) is not the finished run's end, which cannot be continued; delete the folder")
            O.load(str(self.out / ck["state_file"]))
            self.state = ck["state"]
            self.rows = rows[:ck["n_rows"]]
            if self.rows:  # wall_seconds goes on from the checkpoint's: a resumed run's cost is its whole time
                self.t0 -= float(self.rows[-1]["wall_seconds"])
            self.resumed = True
            if diff:  # a finished or an unfinished run, now to a longer loading
                self._extend(ck, old, plain, diff)
            else:
                print(f"[{self.label}] resumed from {ck['state_file']} at iteration {O.iter}", flush=True)
        elif done:
            raise SystemExit(f"{self.out}: a finished run without a checkpoint cannot be continued; delete the folder")
        else:
            records.write_json(saved, plain)
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, self._on_signal)

    def _extend(self, ck: dict, old: dict, new: dict, diff: list) -> None:
        """Continue a run, finished or not, to the longer loading of ``new`` (:func:`extends`).
        Before the first step the folder stops looking finished: the checkpoint's state names what
        the run was (``extended_from``: the old values, the table it was taken over from, and the
        commit that ran them, from its provenance; None for a run that had not finished, which has none), ``params.json`` takes
        the new parameters and ``summary.json`` an unfinished status, so a run killed from here on
        resumes as any other."""
        prov = self.out / "provenance.json"
        entry = {**{k: old.get(k) for k in diff}, "git": json.loads(prov.read_text()).get("git") if prov.is_file() else None}
        if self.source:  # taken over from another table's run (take_over)
            entry = {"table": self.source, **entry}
        past = self.state.setdefault("extended_from", [])
        if not past or past[-1] != entry:  # a start killed before its first checkpoint has recorded it
            past.append(entry)
        records.write_json(self.out / "checkpoint.json", {**ck, "state": plain_numbers(self.state)})
        records.write_json(self.out / "params.json", new)
        change = ", ".join(f"{k} {old.get(k)} -> {new.get(k)}" for k in diff)
        records.write_json(self.out / "summary.json", {"status": f"interrupted: extending the run ({change})",
                                                        **self.identity})
        print(f"[{self.label}] extending the run ({change}) from {ck['state_file']} at iteration {O.iter}", flush=True)

    def _on_signal(self, signum, frame) -> None:
        """Ask the scene to stop at the end of the running step (the main thread then checkpoints)."""
        self.stop_signal = signal.Signals(signum).name
        stop_after_step()

    @property
    def label(self) -> str:
        return f"{self.name} {self.P.get('description', '')}".strip()

    def record(self, row: dict, stage: str, strain: float, target: float, ratio: float, done: float | None = None) -> None:
        """Append a history row (``wall_seconds`` added); print progress every few seconds, with the
        ETA from ``done``, the fraction of the run's steps done (default ``strain / target``), at
        the rate since this process began the stage (:func:`shapes.records.eta_seconds`:
        a resumed run's earlier sessions and its preparation do not enter it)."""
        row = {**plain_numbers(row), "wall_seconds": time.time() - self.t0}
        self.rows.append(row)
        now = time.time()
        done = (strain / target if target else 0.0) if done is None else done
        if self.eta_from is None or self.eta_from[0] != stage:  # this process's first row of the stage
            self.eta_from = (stage, now, done)
        if now - self.last_print >= self.every:
            self.last_print = now
            eta = records.eta_seconds(now - self.eta_from[1], done, self.eta_from[2])
            print(f"[{self.label}] {stage}: strain {strain:.4f}/{target:g}, stress ratio {ratio:.3f}, "
                  f"iter {O.iter}, {now - self.t0:.0f} s elapsed, ETA "
                  + (f"{eta:.0f} s" if math.isfinite(eta) else "-"), flush=True)

    def snapshot(self, volume: float, walls=()) -> None:
        """Write ``snap_XXX.npz`` and ``snap_XXX.yade``, then the checkpoint pointing to them."""
        k = self.state["snap"]
        export.snapshot(self.out / f"snap_{k:03d}.npz", volume, walls=walls)
        self.state["snap"] = k + 1
        self.checkpoint(f"snap_{k:03d}{STATE}")
        if os.environ.get(INTERRUPT) and self.state["snap"] >= int(os.environ[INTERRUPT]) and not self.resumed:
            print(f"[{self.label}] interrupted after checkpoint {k} ({INTERRUPT})", flush=True)
            os._exit(EXIT["killed_for_test"])

    def checkpoint(self, state_file: str) -> None:
        """Save the YADE state as ``state_file``, the history, and the checkpoint that points to them."""
        save_state(self.out / state_file)
        records.write_csv(self.out / "history.csv", self.rows)
        records.write_json(self.out / "checkpoint.json", {"state_file": state_file, "n_rows": len(self.rows),
                                                           "iter": O.iter, "state": plain_numbers(self.state)})

    def finish(self, status: str, summary: dict | None = None, inputs=()) -> None:
        """Write history, ``summary.json`` (``status`` first) and provenance; stop the scene after this step.
        A status other than ``done`` sets exit code 3 (a batch job fails alone); the last
        checkpoint stays as the last good state."""
        records.write_csv(self.out / "history.csv", self.rows)
        records.write_json(self.out / "summary.json", {"status": status, **self.identity, **plain_numbers(summary or {})})
        prov = records.provenance(inputs, self.P)
        prov["git"] = self.git
        prov["yade"] = {"version": _yade_version(), "threads": O.numThreads, "resumed": self.resumed}
        if self.state.get("extended_from"):
            prov["extended_from"] = self.state["extended_from"]
        records.write_json(self.out / "provenance.json", prov)
        self.exit_code = EXIT["done"] if status == "done" else EXIT["stopped"]
        self.finished = True  # a signal from now on finds the run ended: its summary stays
        print(f"[{self.label}] {status}", flush=True)
        stop_after_step()

    def interrupted(self, resumable: bool = True, preparation_saved: bool = False) -> None:
        """After a signal: checkpoint the present state (a rerun resumes from it), say so, exit 130.
        ``resumable`` False (a signal during the preparation): no checkpoint is written; a rerun goes
        on with the partly compacted sample if it was saved (``preparation_saved``:
        :func:`yade_cases.sample.cached`), else it prepares the sample again."""
        where = "" if resumable else " during the preparation"
        if resumable:
            self.checkpoint(f"interrupted{STATE}")
        saved = {"prep_saved_at": int(O.iter)} if preparation_saved else {}  # studies.chunks.prepared_iterations
        records.write_json(self.out / "summary.json", {"status": f"interrupted by {self.stop_signal}{where} at iteration "
                                                                 f"{O.iter}", **saved, **self.identity})
        then = ("checkpoint written, a rerun resumes" if resumable else "the partly compacted sample saved, a rerun goes "
                "on with it" if preparation_saved else "a rerun prepares the sample again")
        print(f"[{self.label}] interrupted by {self.stop_signal}{where}; {then}", flush=True)
        sys.exit(EXIT["interrupted"])


def _yade_version() -> str:
    import yade.config
    return str(getattr(yade.config, "version", "?"))
