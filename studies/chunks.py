"""A study longer than a session, run in chunks whose small outputs are committed:
``scripts/study-chunk TABLE SCENE [--hours H] [--cores C] [--dry-run]``.

A line of ``TABLE`` is *done* when ``results/studies/<table>/runs/<description>/`` holds its
collected outputs (``params.json``, ``summary.json``, ``provenance.json``, ``history.csv`` and the
snapshot analysis ``analysis.json``/``analysis.csv``, with ``line.json`` naming the table line and
the SHA-256 of its cells). Those are small and committed; the snapshots and YADE states stay in
the run folder (``$RUNS_ROOT/<scene>/<table>/<description>``: :func:`shapes.records.table_runs`; not committed). A line whose cells changed
since it was collected is not done (its old outputs are replaced when it is collected again).

Each call runs the next *chunk*: the lines not yet done, those begun first (checkpointed, or
with their preparation saved: :func:`prepared_iterations`) and each group in table order, as
many as the cost estimate (:func:`estimate_seconds`) lets start on ``C`` cores within ``H``
hours with :data:`MIN_CHUNK_SECONDS` left to compute (yade-batch keeps ``C`` one-thread jobs
busy; :func:`plan` simulates that), and every core's first line whatever its length.
No call runs longer than its wall limit (``--stop-after``, 1.1 ``H`` by default, and no later than
``--deadline``, a time of day: :func:`deadline_seconds`): then the batch is
stopped (:func:`run_batch`), its runs checkpoint between two steps, and the next call resumes
them, so a line longer than a session runs over several calls, each priced at what is left of it
(:func:`left_fraction`). The estimate is the
loading's sphere-steps (particles x spheres per particle x strain / inertial number x
sqrt(sigma_ref / sigma) x sqrt(E / E_ref), the steps at a fixed inertial number: the true axial
strain of a biaxial line, the shear strain of a direct shear's sheared zone, :func:`work`) plus the
preparation's (the same without strain / inertial number), with a coefficient taken from the
lines of this table already done (their measured wall time; per template, since clumps and
discs differ beyond their spheres: :func:`calibrate_each`) and from the carried ones as far as
they ran (:func:`carried_progress`), else :data:`DEFAULT_COST`.
Each run is analysed (:mod:`analysis.analyze`) and collected as soon as it has ended (done, or
stopped by a guard: its summary says so, and its process no longer holds the folder's lock), while
the batch's other runs go on (the chunk looks every :data:`POLL_SECONDS`); a run that did not
finish is left to the next call (it resumes from its last snapshot). After each collection
``results/studies/<table>/summary.csv`` and the headline
table of the cells with their 95 % intervals (``headline.md``) are rebuilt from every collected
line (:mod:`analysis.study_summary`, :mod:`analysis.headline`), with the size convergence (:mod:`analysis.size`)
the loading length (:mod:`analysis.strain_length`) and the critical state on the seeds' mean curves
(:mod:`analysis.ensemble`), when the chunk collected a line: one that collected none leaves them,
and their provenance, as they were (:func:`summarise`). Exit status: 0 when the chunk's lines were
all collected, 1 when some were not (named), 2 on bad input, :data:`STOPPED` when the wall limit
stopped the batch, :data:`NOTHING_FITS` when ``--finish`` found no line to start, :data:`INTERRUPTED`
when SIGTERM or SIGINT stopped it (its batch's runs checkpointed first).

Where run folders do not outlive a session (a fresh machine each time), ``--carry`` packs the
lines a chunk left unfinished into the results folder, to commit, and every call restores such
packs first (:mod:`studies.carry`).

The workflow (``scripts/reproduce``) and a later session call the same command and continue with
the lines that are left; ``--status`` prints the done and remaining lines and the estimate of the
rest.
"""
from __future__ import annotations

import argparse
import datetime as dt
import functools
import hashlib
import json
import math
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

from analysis import loading
from shapes import records
from shapes.clumps import library
from studies import carry
from yade_cases import launcher, params as scene_params

#: Collected from a finished run folder (the small outputs; never the snapshots or states).
COLLECT = ("params.json", "summary.json", "provenance.json", "history.csv", "analysis.json", "analysis.csv")

#: Cost coefficients before any line of the table is done, from the full-size rhombus line of the
#: cost study (``results/numerics/cost.json``: 2000 clumps of 4 spheres, 30 % strain at I = 1e-3
#: and 1.6 MPa, 582 s of loading and 338 s of preparation on one core): seconds per sphere-step
#: unit of :func:`work`, for the loading and for the preparation. Measured against it (one core):
#: 800 discs to 40 % at I = 2e-4 886 s, 3.0 times less than 800 rhombus clumps (4 spheres);
#: 300 3D sea clumps (12 spheres) 11 times 1000 3D spheres a particle (``size_3d.table``'s comment).
DEFAULT_COST = {"loading": 582.0 / (2000 * 4 * -math.log(1 - 0.3) / 1e-3), "preparation": 338.0 / (2000 * 4)}
#: A 3D sphere-step's cost in units of DEFAULT_COST's 2D one (more contacts a sphere): 1000 3D
#: spheres and 300 3D sea clumps to 40 % at I = 2e-4 cost 3.2 and 3.0 times it, measured with three
#: jobs on the 2 cores (``size_3d.table``'s comment, there 3.4 and 3.2 with the loading counted in
#: engineering strain), so somewhat less alone. A table's done lines calibrate either.
DIM_COST = {2: 1.0, 3: 2.8}
#: The stress and the contact modulus at which :func:`work` counts one unit per sphere and unit
#: strain / I, and one unit of preparation per sphere (Pa): the cost study's line's.
SIGMA_REF, YOUNG_REF = 1.6e6, 3.2e9
#: A direct-shear sphere-step's cost in units of a 3D biaxial one (DIM_COST[3]): measured over
#: estimated on seed1_reduced's six runs (282 spheres or sea clumps, L = 8 d50, E = 2e8 Pa,
#: 50-200 kPa, one core): sea clumps 3.0-3.8, spheres 1.3-2.6 (their preparation a larger share);
#: the clump lines, which make most of a table's cost, set it.
SHEAR_COST = 3.0
#: One chunk's budget on this machine (h; the default ``--hours``): its wall limit, 1.1 times it, is
#: the two hours a command may run here (a session is 3 h on 2 cores, and the tests and the
#: commits take most of the third). A line estimated longer on one core does not finish in one
#: chunk: it finishes here only over several, where its run folder ($RUNS_ROOT) outlives the
#: session (a new checkout has none) or is carried in the repository (``--carry``: :mod:`studies.carry`),
#: else on a cluster; :mod:`studies.cluster` lists such lines and ``--finish`` does not start them.
CHUNK_HOURS = 1.8
#: Exit status of a call whose batch the wall limit stopped (its runs checkpointed; the next call
#: resumes them): the ``--until-done`` loop goes on after it.
STOPPED = 3
#: Exit status of a ``--finish`` call of which no line left is expected to end within the budget:
#: nothing was started, and another call with the same budget starts nothing either.
NOTHING_FITS = 4
#: Exit status of a call stopped by SIGTERM or SIGINT (:func:`run_batch`): its batch's runs
#: checkpointed and what had finished is collected; ``--until-done`` starts no further chunk.
INTERRUPTED = 130
#: A run still alive this long after the stop signal is killed (s); checkpointing takes seconds.
STOP_GRACE = 600.0
#: The shortest chunk a ``--deadline`` still starts (s): less would checkpoint before it computed;
#: also the time left to a core for :func:`plan` to start a line late in a chunk.
MIN_CHUNK_SECONDS = 600.0
#: A ``--deadline`` stops the batch this long before it (s), for the runs' checkpoints and the
#: collection of the finished lines, so that the call has ended by then.
DEADLINE_MARGIN_SECONDS = 300.0
#: How often a chunk looks for runs of its batch that have ended, to collect them at once (s).
#: Before, a line that ended an hour before its partner waited that hour uncollected.
POLL_SECONDS = 60.0
#: The fewest done lines whose measured / estimated ratios give a price's range (:func:`calibrate`).
SPREAD_LINES = 3
#: The least share of its loading a carried line must have run to take part in the calibration
#: (:func:`carried_progress`): the loading's start holds the stage change and its first snapshot.
BEGUN_SHARE = 0.1



def line_key(line: dict) -> str:
    """SHA-256 of a table line's cells (its physical line number left out)."""
    cells = {k: v for k, v in line.items() if k != "line"}
    return hashlib.sha256(json.dumps(cells, sort_keys=True, default=str).encode()).hexdigest()


def _value(line: dict, names, default: float) -> float:
    for n in names:
        if n in line:
            return float(line[n])
    return float(default)


@functools.lru_cache(maxsize=None)
def spheres_per_particle(templates: str) -> float:
    """:func:`shapes.clumps.library.spheres_per_particle` of a ``templates`` cell, read once."""
    return library.spheres_per_particle(templates)


def is_direct_shear(line: dict) -> bool:
    """Whether a table line is a direct shear: it names its box (``length``), or a shear
    ``displacement`` and no axial ``strain``."""
    return "length" in line or ("displacement" in line and "strain" not in line)


def loading_length(line: dict, x: float = 0.0) -> float:
    """The loading of a table line still to run from ``x``, in the measure its steps follow: the
    biaxial scenes load at a constant true strain rate, so :func:`analysis.loading.true_strain_left`
    (iterations measured 0.80 from 40 % to 60 % against the first 40 % on an 800-clump run); the
    direct shear at a constant velocity, so displacement / L - x."""
    if not is_direct_shear(line):
        return loading.true_strain_left(x, _value(line, ("strain",), 0.25))
    return max(_value(line, ("displacement",), 0.0) - x, 0.0)


def work(line: dict) -> tuple[float, float]:
    """The loading's and the preparation's size of a table line: (particles x spheres per
    particle x strain / I x sqrt(SIGMA_REF / sigma) x sqrt(E / YOUNG_REF), the same without
    strain / I), the steps at a fixed inertial number times the spheres (the time step goes as
    1 / sqrt(E)). The preparation's steps scale as the loading's with the stress and the modulus:
    a compaction settles over a few inertial times d sqrt(rho / sigma), of steps d sqrt(rho / E)
    (the preparations of ``seed2_paper``'s 2000 discs, their samples' ``prep_iterations``: 1.4e5 at
    100 kPa, 1.0-1.6e5 at 200 kPa, 6.4-7.6e4 at 400 kPa, 3.6-4.9e4 at 800 kPa; a power -0.69 +- 0.26
    of the stress, 95 %, over the nine). The strain is the true axial strain of
    :func:`loading_length` for a biaxial line; for a direct-shear line (one that names its box
    ``length``) the shear strain of the zone the rate is set for, the
    displacement over :data:`analysis.loading.SHEAR_BAND` d50 or the ``height`` when lower, with the
    :func:`analysis.loading.box_particles` of its box, in 3D, times :data:`SHEAR_COST`. The
    templates are those of the ``templates`` cell (spheres when it has none); a 3D line (``dim`` 3,
    or a direct shear) costs :data:`DIM_COST` times more a sphere-step.

    Raises
    ------
    ValueError
        A ``templates`` cell naming no clump file, or a direct-shear line without its box (named,
        with the fix).
    """
    inertial = _value(line, ("inertial",), scene_params.SHARED["inertial"].default)
    sigma = _value(line, ("sigma3", "sigma_n", "confining_stress_pa"), SIGMA_REF)
    young = _value(line, ("young",), scene_params.SHARED["young"].default)
    members = spheres_per_particle(str(line.get("templates", "spheres")))
    if is_direct_shear(line):
        length, height = _value(line, ("length",), 0.0), _value(line, ("height",), 0.0)
        if not (length > 0 and height > 0 and "displacement" in line):
            raise ValueError(f"line {line.get('line', '?')} ({line.get('description', '?')}): a direct-shear line is "
                             f"priced by its box and travel; give it positive length and height columns (d50, not "
                             f"{length:g} and {height:g}) and a displacement column (L)")
        n = loading.box_particles(length, height, _value(line, ("spread",), scene_params.SHARED["spread"].default))
        strain = loading_length(line) * length / loading.sheared_height(_value(line, ("band",), loading.SHEAR_BAND), height)
        dim, factor = 3, SHEAR_COST
    else:
        n = _value(line, ("n", "particles"), 400)
        strain, dim, factor = loading_length(line), int(_value(line, ("dim",), 2)), 1.0
    prep = DIM_COST[dim] * n * members * math.sqrt(SIGMA_REF / sigma) * math.sqrt(young / YOUNG_REF)
    return factor * prep * strain / inertial, prep


def estimate_seconds(line: dict, cost: dict, left: float = 1.0) -> float:
    """One core's wall time for a table line (s) under the coefficients ``cost``: one set
    (``loading``, ``preparation``), or one per template as :func:`calibrate_each` gives.
    ``left``: the fraction of the loading still to run (a run resumed from a checkpoint, whose
    preparation is done: :func:`left_fraction`); 1 for a line not begun."""
    return sum(estimate_parts(line, cost, left))


def estimate_parts(line: dict, cost: dict, left: float = 1.0) -> tuple[float, float]:
    """:func:`estimate_seconds` as (loading, preparation) seconds; the preparation is 0 for a run
    resumed from a checkpoint (``left`` < 1)."""
    if "loading" not in cost:
        cost = cost.get(str(line.get("templates", "")), cost[""])
    load, prep = work(line)
    return cost["loading"] * load * left, (cost["preparation"] * prep if left >= 1.0 else 0.0)


def left_fraction(run_folder: Path, line: dict) -> float:
    """The fraction of a line's loading still to run (:func:`loading_length` from ``x`` at its run
    folder's checkpoint, the history row the resume starts from, over the whole), 1 when the
    folder has no checkpoint (not begun, or stopped in the preparation: its preparation, which goes
    on from the partly compacted sample, is then priced whole)."""
    try:
        n_rows = int(json.loads((run_folder / "checkpoint.json").read_text())["n_rows"])
        with open(run_folder / "history.csv") as f:
            head, *rows = f.read().splitlines()[: n_rows + 1]
        x = float(rows[-1].split(",")[head.split(",").index("x")])
    except (OSError, ValueError, KeyError, IndexError):
        return 1.0
    whole = loading_length(line)
    return min(1.0, max(0.0, loading_length(line, x) / whole)) if whole > 0 else 0.0


def left_fractions(table, scene, lines: list[dict]) -> dict:
    """:func:`left_fraction` of each of a table's ``lines`` (description -> fraction), from their run
    folders ``$RUNS_ROOT/<scene>/<table>/<description>`` (``table`` and ``scene`` a file or stem each);
    a line not begun that ``continues`` another table's finished run starts from that run's end
    (:func:`yade_cases.runfolder.take_over`), so its fraction is the one left from there."""
    runs = records.table_runs(table, scene)

    def folder(ln):
        own = runs / ln["description"]
        if ln.get("continues") and not (own / "params.json").is_file():
            source = records.table_runs(ln["continues"], scene) / ln["description"]
            return source if finished(source) else own
        return own
    return {ln["description"]: left_fraction(folder(ln), ln) for ln in lines}


def cut(line: dict, x: float) -> dict:
    """The table line loaded only to ``x`` (its ``strain``, or a direct shear's ``displacement``,
    set to ``x``): what a run stopped there has run, to price with :func:`work`."""
    return {**line, ("displacement" if is_direct_shear(line) else "strain"): x}


def carried_progress(out: Path, line: dict) -> tuple[dict, float] | None:
    """(the line :func:`cut` at its carried checkpoint, the run's wall seconds up to it) of a line
    carried in ``out/carry`` (:mod:`studies.carry`: committed, like a done line); None when it has
    no pack, a stale one (another version of the line), or one that has run less than
    :data:`BEGUN_SHARE` of its loading. Such a line prices its template as a done line does: a
    template none of whose lines is done yet would otherwise take the other templates' coefficient,
    which counts spheres but not the time step (the rhombus steps at 2.1e-7 s at 1.6 MPa, the discs
    at 1.8e-7)."""
    pack = carry.pack_path(out, line["description"])
    try:
        manifest = carry.read_manifest(pack)
        if manifest["key"] != line_key(line):
            return None
        with open(pack / "history.csv") as f:
            head, *rows = f.read().splitlines()[: int(manifest["n_rows"]) + 1]
        cols, row = head.split(","), rows[-1].split(",")
        x, seconds = float(row[cols.index("x")]), float(row[cols.index("wall_seconds")])
    except (OSError, ValueError, KeyError, IndexError):
        return None
    whole = loading_length(line)
    if whole <= 0 or 1 - loading_length(line, x) / whole < BEGUN_SHARE:
        return None
    return cut(line, x), seconds


def calibrate(done: list[tuple[dict, float]]) -> dict:
    """Cost coefficients scaled to the measured wall times of done lines ((line, seconds) pairs):
    :data:`DEFAULT_COST` times the median ratio measured / estimated (the default alone when
    none is done), with ``spread``: the smallest and largest ratio over that median, what the done
    lines' own prices missed by (the machine's load moves a line's speed by up to a factor 2;
    None with fewer than :data:`SPREAD_LINES` lines)."""
    ratios = sorted(s / estimate_seconds(ln, DEFAULT_COST) for ln, s in done if s > 0)
    if not ratios:
        return dict(DEFAULT_COST)
    m = ratios[len(ratios) // 2] if len(ratios) % 2 else 0.5 * (ratios[len(ratios) // 2 - 1] + ratios[len(ratios) // 2])
    return {**{k: v * m for k, v in DEFAULT_COST.items()},
            "spread": (ratios[0] / m, ratios[-1] / m) if len(ratios) >= SPREAD_LINES else None}


def estimate_range(line: dict, cost: dict, left: float = 1.0) -> tuple[float, float] | None:
    """A line's :func:`estimate_seconds` (``left`` as there) times its coefficients' ``spread`` (s, s): its
    template's, else (fewer than :data:`SPREAD_LINES` lines of it done) that of all the done lines
    together (the ``""`` set of :func:`calibrate_each`); None where neither has one."""
    own = cost if "loading" in cost else cost.get(str(line.get("templates", "")), cost[""])
    spread = own.get("spread") or ("loading" not in cost and cost[""].get("spread"))
    if not spread:
        return None
    est = estimate_seconds(line, own, left)
    return est * spread[0], est * spread[1]


def calibrate_each(done: list[tuple[dict, float]]) -> dict:
    """:func:`calibrate` per template (the ``templates`` cell: a line's shape), from the done lines
    of that template, with ``""`` for all done lines together (the coefficients of a template none
    of whose lines is done yet). :func:`work` counts spheres, which prices a new template within
    about a third; its own lines do the rest (size_2d: 800 rhombus clumps of 4 spheres 2587-2766 s
    to 40 %, 800 discs 886 s, 3.0 times less, not 4)."""
    out = {"": calibrate(done)}
    for t in {str(ln.get("templates", "")) for ln, _ in done}:
        out[t] = calibrate([(ln, s) for ln, s in done if str(ln.get("templates", "")) == t])
    return out


def plan(todo: list[dict], hours: float, cores: int, cost: dict, left: dict | None = None,
         finish: bool = False) -> tuple[list[dict], float]:
    """The next chunk, from a simulated schedule (each line to the first free core): the lines
    begun (``left`` < 1: their checkpoints wait in run folders) before the others, each group in
    ``todo``'s order, as long as a core is free :data:`MIN_CHUNK_SECONDS` before ``hours`` end; a
    line that does not end by then is stopped at the wall limit, and a later call resumes it (from
    its checkpoint, or from its partly compacted sample when the stop came in its preparation:
    :func:`yade_cases.sample.cached`), so no core waits idle for the chunk's end. Every core's
    first line is taken whatever its length.
    With ``finish``, only lines expected to end within ``hours``, the longer ones passed over for
    the next that fit (where a stopped line's run folder would not outlive the session).
    ``left``: description -> fraction of the loading still to run (:func:`left_fraction`; 1 when
    absent). Returns the lines and the schedule's estimated length (s; 0 for no line; more than
    ``hours`` when a line runs past them)."""
    free, chunk, left = [0.0] * max(1, cores), [], left or {}
    budget = hours * 3600
    for ln in sorted(todo, key=lambda ln: left.get(ln["description"], 1.0) >= 1.0):  # stable: begun lines first
        k = min(range(len(free)), key=free.__getitem__)
        loading_s, preparation_s = estimate_parts(ln, cost, left.get(ln["description"], 1.0))
        if free[k] + loading_s + preparation_s > budget:
            if finish:  # passed over for the next that fits
                continue
            if free[k] > 0 and free[k] + MIN_CHUNK_SECONDS > budget:  # no core free early enough
                break
        free[k] += loading_s + preparation_s
        chunk.append(ln)
    return chunk, max(free)


def processes() -> dict[int, tuple[str, int, int]]:
    """Every process now, from ``/proc`` (Linux): pid -> (state, parent pid, process group)."""
    out = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        if (fields := _stat(stat)) is not None:
            out[int(stat.parent.name)] = fields
    return out


def _stat(path: Path) -> tuple[str, int, int] | None:
    """(state, parent pid, process group) from one ``/proc/<pid>/stat``; None once it has ended."""
    try:
        state, ppid, pgrp = path.read_text().rsplit(")", 1)[1].split()[:3]  # the name may hold spaces
    except (OSError, ValueError):
        return None
    return state, int(ppid), int(pgrp)


def descendants(pid: int) -> list[int]:
    """The processes below ``pid`` (children, grandchildren...)."""
    parent = {p: ppid for p, (_state, ppid, _pgrp) in processes().items()}
    out, front = [], [pid]
    while front:
        front = [c for c, p in parent.items() if p in front]
        out += front
    return out


def alive(pid: int) -> bool:
    """Whether process ``pid`` exists (and is not a zombie)."""
    fields = _stat(Path(f"/proc/{pid}/stat"))
    return fields is not None and fields[0] != "Z"


class _Signalled(Exception):
    """SIGTERM or SIGINT reached the chunk while its batch ran."""


def _raise_signalled(signum, frame):
    raise _Signalled(signal.Signals(signum).name)


def run_batch(cmd: list, env: dict, stop_after: float, on_poll=None) -> str | None:
    """Run the batch command ``cmd``, calling ``on_poll()`` (if given) every :data:`POLL_SECONDS`
    while it runs; if it is still running after ``stop_after`` seconds, or the
    chunk itself gets SIGTERM or SIGINT (Ctrl-C, a cluster's or a session's end), stop it: SIGTERM
    to it and every process below it at once (yade-batch then starts no further job; each run
    checkpoints between two steps and exits, :mod:`yade_cases.runfolder`), and wait until all have
    ended (killed after :data:`STOP_GRACE`). The batch runs in a process group of its own, and
    every process of that group is stopped too: a run whose parent ended first (yade-batch killed
    by hand) is no longer below the batch, and once kept running with nothing to stop it. A batch
    that ends by itself leaving such a run behind has it stopped the same way. Returns None when
    the batch ended by itself, else why it was stopped: ``"wall limit"`` or the signal's name.
    (Before the signal was handled here, a killed chunk left its batch running without it: nothing
    collected what it then finished.)"""
    previous = {sig: signal.signal(sig, _raise_signalled) for sig in (signal.SIGTERM, signal.SIGINT)}
    proc = None
    try:
        proc = subprocess.Popen(cmd, env=env, cwd=records.REPO, start_new_session=True)
        end = time.time() + stop_after
        while True:
            try:
                proc.wait(timeout=max(0.0, min(POLL_SECONDS, end - time.time())))
                break
            except subprocess.TimeoutExpired:
                if time.time() >= end:
                    raise
                if on_poll is not None:
                    on_poll()
        if left := group_members(proc.pid):
            print(f"[chunk] the batch ended leaving {len(left)} process(es) of it running: stopping them (a run "
                  "checkpoints; the next call resumes it)", flush=True)
            stop_all(proc, left)
        return None
    except subprocess.TimeoutExpired:
        why = "wall limit"
        print(f"[chunk] wall limit of {stop_after / 3600:.2f} h reached: stopping the batch (its runs checkpoint; the "
              "next call resumes them)", flush=True)
    except _Signalled as sig:
        why = str(sig)
        print(f"[chunk] {why}: stopping the batch (its runs checkpoint; the next call resumes them)", flush=True)
        if proc is None:
            return why
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    stop_all(proc, [proc.pid, *descendants(proc.pid)])
    return why


def stop_all(proc: subprocess.Popen, pids: list[int]) -> None:
    """SIGTERM to ``pids`` and to every process of ``proc``'s process group, then wait until all
    have ended, killing what is left after :data:`STOP_GRACE`."""
    def targets():  # asked again each time: a member of the group may start meanwhile
        return sorted({*pids, *group_members(proc.pid)})
    signal_all(targets(), signal.SIGTERM)
    proc.wait()
    end = time.time() + STOP_GRACE
    while any(alive(p) for p in targets()) and time.time() < end:
        time.sleep(0.5)
    signal_all([p for p in targets() if alive(p)], signal.SIGKILL)


def group_members(pgid: int) -> list[int]:
    """The live (not zombie) processes of process group ``pgid``."""
    return sorted(p for p, (state, _ppid, pgrp) in processes().items() if state != "Z" and pgrp == pgid)


def signal_all(pids: list[int], sig: int) -> None:
    """Send ``sig`` to each of ``pids``; one that has ended meanwhile is skipped."""
    for pid in pids:
        try:
            os.kill(pid, sig)
        except ProcessLookupError:
            pass


def collected(out: Path, line: dict) -> bool:
    """Whether ``out/runs/<description>`` holds this very line's collected outputs."""
    f = out / "runs" / line["description"] / "line.json"
    try:
        return json.loads(f.read_text())["key"] == line_key(line)
    except (OSError, ValueError, KeyError):
        return False


def other_scenes(out: Path, scene: str) -> list[str]:
    """The collected runs under ``out/runs`` whose ``params.json`` names a scene other than
    ``scene`` (a scene file's stem, e.g. ``periodic_biaxial``), sorted; runs that name none are left out."""
    found = []
    for f in sorted((Path(out) / "runs").glob("*/params.json")):
        try:
            named = json.loads(f.read_text()).get("scene")
        except (OSError, ValueError, AttributeError):
            continue
        if named is not None and named != scene:
            found.append(f"{f.parent.name} ({named})")
    return found


def wall_seconds(run_folder: Path) -> float:
    """A collected or finished run's wall time: its history's last ``wall_seconds`` (s), 0 if none."""
    try:
        with open(run_folder / "history.csv") as f:
            head, *rows = f.read().splitlines()
        return float(rows[-1].split(",")[head.split(",").index("wall_seconds")]) if rows else 0.0
    except (OSError, ValueError, IndexError):
        return 0.0


def collect(run_folder: Path, out: Path, line: dict, table: Path) -> Path:
    """Copy a finished run's small outputs (:data:`COLLECT`) into ``out/runs/<description>``,
    swapped in whole, with ``line.json`` (table, line, key, wall time)."""
    dest = out / "runs" / line["description"]
    with records.swapped_folder(dest, inputs=[run_folder / "summary.json"], parameters={"line": line["line"]}) as new:
        for name in COLLECT:
            if (run_folder / name).is_file():
                shutil.copy2(run_folder / name, new / name)
        records.write_json(new / "line.json", {"table": records.portable_path(table), "line": line["line"],
                                               "key": line_key(line), "wall_seconds": wall_seconds(run_folder)})
    return dest


def summarise(out: Path) -> None:
    """Rebuild a study's summaries from every run collected under ``out/runs``: the run table, the
    cells' intervals, the size convergence (a one-size table gets its per-size intervals only), the runs
    longer than 40 % judged at 40 % too (written only when there are some), and each cell's critical
    state on its seeds' mean curves (cells of two seeds or more). Called only after a chunk collected a
    line, so that a chunk which collected nothing leaves the summaries and their provenance as they were."""
    for module in ("analysis.study_summary", "analysis.headline", "analysis.size", "analysis.strain_length",
                   "analysis.ensemble"):
        subprocess.run([sys.executable, "-m", module, str(out / "runs"), "--out", str(out)], check=False, cwd=records.REPO)


class Taken:
    """The lines of a chunk collected so far; calling it collects each line whose run has ended
    (:func:`finished` and no longer :func:`shapes.records.in_use`: its process has written
    everything) and then rebuilds the summaries (:func:`summarise`). While the batch runs, only a
    run that ended since the chunk began is taken (its ``summary.json`` rewritten since): a folder
    that held a finished run before, of a line since changed or extended, is the old run until its
    job has run. The ``final`` call, after the batch, takes every finished run, as its job has had
    its turn. A call cut short by a signal (the chunk's, during the analysis or the summaries)
    leaves what it did not end to the next call: an interrupted collection is redone, an
    interrupted rebuild too."""

    def __init__(self, chunk: list[dict], runs: Path, out: Path, table: Path):
        self.chunk, self.runs, self.out, self.table = chunk, runs, out, table
        self.lines: list[dict] = []
        self.stale = False  # a line collected since the summaries were last rebuilt
        self.before = {ln["description"]: self._stamp(ln) for ln in chunk}

    def _stamp(self, line: dict) -> int | None:
        try:
            return (self.runs / line["description"] / "summary.json").stat().st_mtime_ns
        except OSError:
            return None

    def __call__(self, final: bool = False) -> None:
        for ln in self.chunk:
            folder = self.runs / ln["description"]
            if ln in self.lines or not finished(folder) or records.in_use(folder):
                continue
            if not final and self._stamp(ln) == self.before[ln["description"]]:  # the run found there, not yet rerun
                continue
            subprocess.run([sys.executable, "-m", "analysis.analyze", str(folder)], check=False, cwd=records.REPO)
            collect(folder, self.out, ln, self.table)
            carry.drop(carry.pack_path(self.out, ln["description"]))  # the run ended: nothing to carry
            self.lines.append(ln)
            self.stale = True
            print(f"[chunk] {ln['description']} ended: collected ({len(self.lines)} of {len(self.chunk)})", flush=True)
        if self.stale:
            summarise(self.out)
            self.stale = False


def finished(run_folder: Path) -> bool:
    """A run that ended (done, or stopped by a guard): its summary says so."""
    try:
        status = json.loads((run_folder / "summary.json").read_text())["status"]
    except (OSError, ValueError, KeyError):
        return False
    return not status.startswith("interrupted")


def status(table: Path, out: Path, scene: str | None = None) -> tuple[list[dict], list[dict], dict]:
    """(done lines, remaining lines, calibrated cost per template: :func:`calibrate_each`, on the done
    lines and the carried ones as far as they ran, :func:`carried_progress`) of a table whose runs
    are collected under ``out``.

    Raises
    ------
    ValueError
        ``scene`` given (a scene file's stem) and ``out`` holds runs of another scene (:func:`other_scenes`):
        a line's key names its cells, not its scene, so they would count as this scene's lines done.
    """
    if scene is not None and (mixed := other_scenes(out, scene)):
        raise ValueError(f"{records.portable_path(out)} holds runs of another scene ({mixed[0]}"
                         + (f" and {len(mixed) - 1} more" if len(mixed) > 1 else "") + "), which would count as "
                         f"this scene's lines done: give its runs a folder of their own, --out "
                         f"{records.portable_path(out)}_{scene}")
    lines = launcher.table_lines(table)
    for ln in lines:  # every line's templates exist, before any work
        work(ln)
    done = [ln for ln in lines if collected(out, ln)]
    begun = [p for ln in lines if ln not in done for p in [carried_progress(out, ln)] if p]
    cost = calibrate_each([(ln, wall_seconds(out / "runs" / ln["description"])) for ln in done] + begun)
    return done, [ln for ln in lines if ln not in done], cost


def matching(lines: list[dict], only: str | None) -> list[dict]:
    """The table lines whose description matches the regular expression ``only`` (all when None)."""
    return [ln for ln in lines if not only or re.search(only, ln["description"])]


def results_folder(table, out=None) -> Path:
    """Where a table's collected runs and summary go: ``out``, else ``results/studies/<table's stem>``."""
    return Path(out) if out else records.STUDIES / Path(table).stem


def prepared_iterations(run_folder: Path) -> int:
    """The compaction steps saved by a run that a stop found in its preparation (its summary's
    ``prep_saved_at``: :meth:`yade_cases.runfolder.Run.interrupted`; the next run goes on from
    them), else 0."""
    try:
        return int(json.loads((run_folder / "summary.json").read_text()).get("prep_saved_at", 0))
    except (OSError, ValueError, TypeError, AttributeError):
        return 0


def remaining(table, scene, out, only) -> tuple[int, float, int]:
    """(lines left, their loading left in ``scene``: the sum of :func:`left_fraction`, minus their
    saved preparation steps: :func:`prepared_iterations`) of a table's ``only`` lines; the
    ``--until-done`` loop goes on while this falls (a line collected, loading run, or a preparation
    longer than a chunk carried on)."""
    table = Path(table).resolve()
    todo = matching(status(table, results_folder(table, out))[1], only)
    runs = records.table_runs(table, scene)
    return (len(todo), round(sum(left_fractions(table, scene, todo).values()), 6),
            -sum(prepared_iterations(runs / ln["description"]) for ln in todo))


def restore_carried(lines: list[dict], runs: Path, out: Path) -> None:
    """Unpack each of ``lines``' carried packs (:func:`studies.carry.restore`) into its run folder
    under ``runs`` where the folder is behind it, and say what was done with each pack found."""
    for ln in lines:
        pack = carry.pack_path(out, ln["description"])
        if pack.is_dir():
            done = carry.restore(pack, runs / ln["description"], line_key(ln))
            print(f"[chunk] {ln['description']}: carried pack {records.portable_path(pack)} {done}"
                  + {"restored": " (the run resumes from it)", "behind": " (the run folder is as far on: left)",
                     "stale": " (of another version of the line: left; delete it)",
                     "in use": " (a run holds the folder: left)"}[done], flush=True)


def pack_unfinished(lines: list[dict], runs: Path, out: Path) -> None:
    """Pack each of ``lines``' run folders that holds a checkpoint (:func:`studies.carry.pack`) into
    ``out/carry``, and say so (commit them)."""
    for ln in lines:
        dest = carry.pack(runs / ln["description"], carry.pack_path(out, ln["description"]), line_key(ln))
        if dest is not None:
            size = sum(p.stat().st_size for p in dest.iterdir())
            print(f"[chunk] {ln['description']}: carried to {records.portable_path(dest)} "
                  f"({size / 1e6:.1f} MB; commit it, the next call resumes from it)", flush=True)
        else:
            print(f"[chunk] {ln['description']}: no checkpoint yet (stopped in its preparation): not carried", flush=True)


def deadline_seconds(text: str, now: float) -> float:
    """The epoch time (s) of a ``--deadline``: ``HH:MM`` the next such local time after ``now``
    (today, or tomorrow once it has passed), or an ISO date-time (``2026-12-17T07:20``).

    Raises
    ------
    ValueError
        ``text`` in neither form (named, with both forms).
    """
    try:
        if re.fullmatch(r"\d{1,2}:\d{2}", text):
            hour, minute = (int(x) for x in text.split(":"))
            start = dt.datetime.fromtimestamp(now)
            at = start.replace(hour=hour, minute=minute, second=0, microsecond=0)
            return (at if at > start else at + dt.timedelta(days=1)).timestamp()
        return dt.datetime.fromisoformat(text).timestamp()
    except ValueError:
        raise ValueError(f"--deadline {text!r}: give a local time HH:MM (the next one) or an ISO date-time "
                         "such as 2026-12-17T07:20") from None


def local_iso(epoch: float) -> str:
    """The local ISO date-time (to the second, with its UTC offset) of an epoch time: how a
    ``--deadline`` is passed on and printed."""
    return dt.datetime.fromtimestamp(epoch).astimezone().isoformat(timespec="seconds")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="scripts/study-chunk", description=__doc__.splitlines()[0],
                                 allow_abbrev=False)  # the --until-done loop passes the arguments on by name
    ap.add_argument("table", help="a yade-batch table (yade_cases/tables/*.table)")
    ap.add_argument("scene", help="the scene it runs (yade_cases/biaxial.py or yade_cases/direct_shear.py)")
    ap.add_argument("--hours", type=float, default=None,
                    help=f"the chunk's budget on --cores (default {CHUNK_HOURS:g} h; with --deadline, and neither this "
                         "nor --stop-after given, the time left to the deadline)")
    ap.add_argument("--stop-after", type=float, default=None, metavar="HOURS",
                    help="the wall limit: the batch is stopped then, its runs checkpoint and the next call resumes "
                         "them (default 1.1 x --hours)")
    ap.add_argument("--cores", type=int, default=os.cpu_count() or 1,
                    help="one-thread jobs at once (default: all cores; where two at once share a core's speed, measured by "
                         "scripts/benchmark-scenes --jobs 2, fewer end each line sooner)")
    ap.add_argument("--out", default=None, help="results folder (default results/studies/<table's stem>)")
    ap.add_argument("--dry-run", action="store_true", help="print the next chunk and its estimate, run nothing")
    ap.add_argument("--status", action="store_true", help="print what is done and what is left, run nothing")
    ap.add_argument("--only", default=None, metavar="REGEX",
                    help="run only the lines whose description matches REGEX (e.g. _n800_: a pair of another table's "
                         "lines first); the summary and headline still cover every collected line")
    ap.add_argument("--until-done", action="store_true",
                    help="run chunk after chunk until every line is collected (the workflow's mode; each line is "
                         "collected as its run ends, so a stop loses at most the runs in progress, which checkpoint)")
    ap.add_argument("--finish", action="store_true",
                    help="start only the lines expected to end within the budget, passing longer ones over (a machine "
                         "whose run folders do not outlive the session, where a line stopped at the wall limit is lost; "
                         "python -m studies.cluster lists the lines longer than a session)")
    ap.add_argument("--carry", action="store_true",
                    help="pack each line left unfinished (its checkpoint, history and snapshots' arrays) into "
                         "<out>/carry/ to commit, for a machine whose run folders do not outlive the session: the next "
                         "call, there or on another machine, resumes it from there (studies.carry)")
    ap.add_argument("--deadline", default=None, metavar="HH:MM",
                    help="end by this local time (the next HH:MM, or an ISO date-time; the resolved time is printed): "
                         "a chunk's budget and wall limit end 5 min before it, for the checkpoints and the collection, "
                         "and --until-done starts no chunk after that (a machine booked until then)")
    a = ap.parse_args(argv)
    try:
        re.compile(a.only or "")
    except re.error as err:
        ap.error(f"--only {a.only!r}: not a regular expression ({err})")
    try:
        deadline = None if a.deadline is None else deadline_seconds(a.deadline, time.time())
    except ValueError as err:
        ap.error(str(err))
    if a.until_done and not (a.dry_run or a.status):
        given, one = list(argv if argv is not None else sys.argv[1:]), []
        while given:  # the same arguments without --until-done, and the deadline as one moment for every call
            x = given.pop(0)
            if x == "--deadline":
                given.pop(0)
            elif x != "--until-done" and not x.startswith("--deadline="):
                one.append(x)
        if deadline is not None:
            one += ["--deadline", local_iso(deadline)]
        while (before := remaining(a.table, a.scene, a.out, a.only))[0] > 0:
            if deadline is not None and deadline - time.time() < DEADLINE_MARGIN_SECONDS + MIN_CHUNK_SECONDS:
                print(f"[chunk] the deadline {local_iso(deadline)} is less than "
                      f"{(DEADLINE_MARGIN_SECONDS + MIN_CHUNK_SECONDS) / 60:.0f} min away: the next call goes on",
                      flush=True)
                return STOPPED
            code = main(one)
            if code in (NOTHING_FITS, INTERRUPTED):
                return code
            if remaining(a.table, a.scene, a.out, a.only) >= before:  # nothing collected, advanced or prepared: a
                return code or 1  # failing line would loop for ever
        return 0
    table, scene = Path(a.table).resolve(), Path(a.scene).resolve()
    for p, what in ((table, "table"), (scene, "scene")):
        if not p.is_file():
            ap.error(f"{what} {p} does not exist; give a file of yade_cases/ (e.g. yade_cases/tables/biaxial_tiny.table)")
    booked = deadline is not None and a.hours is None and a.stop_after is None  # the deadline alone sets the chunk
    a.hours = CHUNK_HOURS if a.hours is None else a.hours
    stop_after = 1.1 * a.hours if a.stop_after is None else a.stop_after
    if a.hours <= 0 or a.cores < 1 or stop_after <= 0:
        ap.error(f"--hours {a.hours} --cores {a.cores} --stop-after {stop_after}: all must be positive")
    if deadline is not None:  # the batch stops a margin before it, so that the call has ended by then
        hours_left = (deadline - time.time() - DEADLINE_MARGIN_SECONDS) / 3600
        print(f"[chunk] deadline {local_iso(deadline)}: the batch is stopped by "
              f"{local_iso(deadline - DEADLINE_MARGIN_SECONDS)} ({max(hours_left, 0.0):.2f} h from now)", flush=True)
        if hours_left * 3600 < MIN_CHUNK_SECONDS and not (a.dry_run or a.status):
            print(f"[chunk] that leaves less than {MIN_CHUNK_SECONDS:.0f} s: nothing started", flush=True)
            return STOPPED
        if booked:  # a machine booked until then: the chunk runs to the deadline, not to the default budget
            a.hours, stop_after = max(hours_left, 0.0), max(hours_left, 0.0)
        a.hours, stop_after = min(a.hours, max(hours_left, 0.0)), min(stop_after, max(hours_left, 0.0))
    out = results_folder(table, a.out)
    try:
        done, todo, cost = status(table, out, scene.stem)
    except ValueError as err:  # a faulty table line, named by the reader, or a folder of another scene
        ap.error(str(err))
    todo, n_left = matching(todo, a.only), len(todo)
    try:  # a damaged pack is named before any work
        for ln in todo:
            if (pack := carry.pack_path(out, ln["description"])).is_dir():
                carry.read_manifest(pack)
    except ValueError as err:
        ap.error(str(err))
    runs = records.table_runs(table, scene)
    if not (a.dry_run or a.status):
        restore_carried(todo, runs, out)
    left = left_fractions(table, scene, todo)
    for ln in todo:  # a pack not restored (a dry run, or a folder in use) is priced where it stands: it holds
        pack = carry.pack_path(out, ln["description"])  # the checkpoint and history a run folder would
        if pack.is_dir() and carry.read_manifest(pack)["key"] == line_key(ln):
            left[ln["description"]] = min(left[ln["description"]], left_fraction(pack, ln))
    prepared = {ln["description"]: prepared_iterations(runs / ln["description"]) for ln in todo}
    todo.sort(key=lambda ln: prepared[ln["description"]] == 0)  # a saved preparation first, then the table's order
    rest = sum(estimate_seconds(ln, cost, left[ln["description"]]) for ln in todo) / a.cores / 3600
    ranges = [estimate_range(ln, cost, left[ln["description"]]) for ln in todo]
    span = (f" ({sum(r[0] for r in ranges) / a.cores / 3600:.1f}-{sum(r[1] for r in ranges) / a.cores / 3600:.1f} at the "
            "done lines' smallest and largest measured / estimated)" if todo and None not in ranges else "")
    spent = sum(wall_seconds(out / "runs" / ln["description"]) for ln in done) / 3600
    print(f"[chunk] {table.name}: {len(done)} of {len(done) + n_left} lines done ({spent:.1f} core-hours measured); "
          + (f"--only matches {len(todo)} of the {n_left} left, " if a.only else "")
          + f"the rest about {rest:.1f} h{span} on "
          f"{a.cores} cores (coefficient x{cost['']['loading'] / DEFAULT_COST['loading']:.2f} of the default over all "
          f"done lines, each template's own where some of its lines are done)", flush=True)
    if a.status or not todo:
        for ln in todo:
            f = left[ln["description"]]
            print(f"  left: line {ln['line']} {ln['description']} (about {estimate_seconds(ln, cost, f) / 60:.0f} min"
                  + (f", {100 * (1 - f):.0f} % of its loading done" if f < 1 else "")
                  + (f", its preparation saved at iteration {prepared[ln['description']]}"
                     if prepared[ln["description"]] else "") + ")")
        return 0
    chunk, length = plan(todo, a.hours, a.cores, cost, left, a.finish)
    if not chunk:
        print(f"[chunk] no line left is expected to end within {a.hours:.2f} h (--finish): nothing started; the rest "
              "needs a longer booking, run folders that outlive the session, or the cluster (python -m studies.cluster)",
              flush=True)
        return NOTHING_FITS
    print(f"[chunk] next: {len(chunk)} lines ({', '.join(ln['description'] for ln in chunk)}), about {length / 3600:.2f} h"
          + (f", stopped at {stop_after:.2f} h (the next call resumes what is left)" if length > stop_after * 3600 else ""),
          flush=True)
    if a.dry_run:
        return 0
    t0 = time.time()
    taken = Taken(chunk, runs, out, table)
    stopped = run_batch([str(records.REPO / "scripts" / "batch"), str(table), str(scene),
                         "--lines", ",".join(str(ln["line"]) for ln in chunk)],
                        {**os.environ, "JOBS": str(a.cores)}, stop_after * 3600, on_poll=taken)
    taken(final=True)
    missing = [ln["description"] for ln in chunk if ln not in taken.lines]
    if a.carry:
        pack_unfinished([ln for ln in chunk if ln not in taken.lines], runs, out)
    print(f"[chunk] {len(taken.lines)} of {len(chunk)} lines collected in {(time.time() - t0) / 3600:.2f} h"
          + (f"; not finished (the next call resumes them): {', '.join(missing)}" if missing else "")
          + ("" if taken.lines else "; the study's summaries are left as they were"), flush=True)
    if stopped in ("SIGTERM", "SIGINT"):
        return INTERRUPTED
    return STOPPED if stopped and missing else 1 if missing else 0


if __name__ == "__main__":
    sys.exit(main())
