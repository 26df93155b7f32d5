"""The paper workflow behind ``scripts/reproduce [--full] [--force STEP] [--list]``: bundled
outlines -> 2D descriptors -> 3D grains and their validation -> clumps -> YADE runs -> analysis
-> figures and tables under ``results/`` -> ``results/REPORT.md``.

Each :class:`Step` runs commands of the project's ``scripts/`` (several at once when they are
independent, e.g. the two populations' synthesis; a study's runs go through ``scripts/batch``,
i.e. ``yade-batch`` on all cores). A step is skipped when its stamp (``runs/.reproduce/<mode>/
<step>.json``, local, not committed) holds the same key: the SHA-256 of its commands and of the
contents of its inputs and code (files and folders, upstream steps' outputs among them), and its
outputs exist. A step whose key changed starts from clean outputs (the old ones are kept under
``runs/.reproduce/stale/``, outside ``results/``); one that was interrupted with the same key resumes (a study's finished runs are skipped by the scene itself, an unfinished one
resumes from its last snapshot). ``--force STEP`` reruns one step; the steps after it rerun only if
its outputs changed. ``--adopt STEP`` takes a step's present outputs as done (run folders
collected from a cluster, say). Progress: a line per step with elapsed time and ETA (from the durations the
stamps remember, or the estimates below), and inside a study a line every 15 s with runs done.

Quick mode (default, about 11 min on 2 cores): every shape stage at its published size, and the
two studies at quick sizes (``seed2_quick``, ``seed1_quick`` tables). ``--full`` adds the reduced
and the paper-scale studies and the numerical-quality study (hours: see README).
"""
from __future__ import annotations

import argparse
import hashlib
import json
import os
import shutil
import signal
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))  # run as a file (scripts/reproduce sets PYTHONPATH too)

from shapes.records import code as project_code, paths  # noqa: E402
from yade_cases import launcher  # noqa: E402  (the table reader; never imports YADE)
from studies import cluster  # noqa: E402  (the tables left to a cluster)
from studies import grid  # noqa: E402  (the paper-scale tables' cells)

REPO = paths.REPO
OUTLINES = "shapes/data/stoyan_sand/sand_outlines_long.csv"
#: Files the analysis writes into run folders: not part of a run's result.
DERIVED = {"analysis.csv", "analysis.json"}
LIB2D, SEA = "results/clumps/library_2d/seed2_*.npz", "results/clumps/library_3d/sea/*.npz"
#: the size series whose seeds' scatter plans the seeds of the tables (analysis/seeds.py)
SIZE_SERIES = ("results/studies/size_2d/runs", "results/studies/size_3d/runs")
#: the run folders of the loading-rate series at 1600 discs (analysis/rate.py --runs): 2e-4 in the size series
RATE_SERIES = ("results/studies/size_2d/runs", "results/studies/rate_2d/runs")
#: the periodic cell's sizes, over the studies that ran the cell (one scene: analysis.size refuses a mix); a sample
#: taken on to 60 % (strain_length_periodic) counts at its longest loading (analysis.size.load_series)
CELL_SIZE_SERIES = ("results/studies/walls_vs_periodic/runs", "results/studies/seed2_paper_periodic_biaxial/runs",
                    "results/studies/strain_length_periodic/runs")
#: walls_vs_periodic's hours: its n = 800 lines 2.4 h (size_2d's 10.5 h by particle-steps, those
#: lines 4800 / 36000 of them, times 1.7, the periodic cell's cost per particle-step over the walls'),
#: its n = 1600 lines about 4 h on 2 cores (scripts/study-chunk --status calibrated on the n = 800 ones)
WALLS_VS_PERIODIC_H = 6.4


@dataclass
class Step:
    """One stage: ``commands`` (run at once, each a list of words; ``{runs}`` is the mode's run
    root), the files and folders its result depends on (``inputs``; ``code`` beyond what
    :func:`step_code` finds from the commands), what it writes (``outputs``), whether a changed
    key cleans them first, and its expected duration (s)."""
    name: str
    commands: list[list[str]]
    inputs: list[str]
    code: list[str]
    outputs: list[str]
    estimate: float
    clean: bool = True
    watch: tuple[str, str] | None = None  # (a study's table, its scene): progress lines count its finished runs
    env: dict = field(default_factory=dict)


def study(table: str, scene: str, inputs: list[str], estimate: float, name: str | None = None) -> list[Step]:
    """A study's runs (one yade-batch table in one scene: steps ``<name>_runs``) and its analysis (the
    snapshots and the figures that declare the scene, then the summary with their micro-data:
    ``<name>_analysis``, into ``results/studies/<name>``). ``name`` is the table's stem, or
    ``<table>_<scene>`` for a table run in a second scene (studies/cluster.py's entries)."""
    name = name or table
    runs, out = str(paths.table_runs(table, scene, "{runs}")), f"results/studies/{name}"
    tab = f"yade_cases/tables/{table}.table"
    return [Step(f"{name}_runs", [["scripts/batch", tab, f"yade_cases/{scene}"]], [tab, *inputs], [],
                 [runs], estimate, watch=(tab, scene)),
            Step(f"{name}_analysis", [["scripts/figures", runs, "--out", out, "--scene", Path(scene).stem],
                                     ["scripts/summarise-runs", runs, "--out", out]],  # after the snapshot analysis
                 [runs], [], [out], 15, clean=False)]


def steps(full: bool) -> list[Step]:
    """The workflow, in order (each step's inputs come from earlier ones)."""
    sea = [f"results/synthesis/sea/grain_{k:04d}.stl" for k in range(10)]
    river = [f"results/synthesis/river/grain_{k:04d}.stl" for k in range(10)]
    out = [
        Step("characterize_2d", [["scripts/characterize-2d", OUTLINES, "--out", "results/characterize_2d"]],
             [OUTLINES], [], ["results/characterize_2d"], 5, clean=False),
        Step("seed2_shapes", [["scripts/seed2-shapes", "--out", "results/seed2_shapes"]], [], [],
             ["results/seed2_shapes"], 2, clean=False),
        Step("clumps_2d", [["scripts/make-clumps", "seed2:all", OUTLINES, "--n-spheres", "10", "--out",
                            "results/clumps/library_2d"]], [OUTLINES], [], ["results/clumps/library_2d"], 20),
        Step("synthesis_3d", [["scripts/synthesize-3d", "--descriptors", "results/characterize_2d", "--group", g,
                               "--n", "200", "--out", f"results/synthesis/{g}"] for g in ("sea", "river")],
             ["results/characterize_2d/descriptors.csv", "results/characterize_2d/pca.json"], [],
             ["results/synthesis/sea", "results/synthesis/river"], 320, clean=False),
        # the studies' 3D library is refined (shapes/clumps/refine.py): on its own grains the refinement cuts the
        # median volume error from 3.0 % to 0.15 % and the inertia error from 8.8 % to 1.0 %, for about 35 s more
        # per clump (results/clumps/library_refinement.md)
        Step("clumps_3d", [["scripts/make-clumps", *g, "--n-spheres", "12", "--out", f"results/clumps/library_3d/{p}",
                            "--seed", "1"] for p, g in (("sea", sea), ("river", river))],
             [*sea, *river], [], ["results/clumps/library_3d/sea", "results/clumps/library_3d/river"], 750),
        *study("seed2_quick", "biaxial.py", [LIB2D], 140),
        *study("seed1_quick", "direct_shear.py", [SEA], 80),
        # the seeds a +-1 degree interval needs at seed 2's paper size, from the 2D and 3D size series' scatter
        # (analysis/seeds.py): seed2_paper.table has that many at 1.6 MPa
        Step("seeds_plan", [[sys.executable, "-m", "analysis.seeds", *SIZE_SERIES, "--at", "2000",
                             "--half-width", "1", "--out", "results/studies"]], list(SIZE_SERIES), [],
             [f"results/studies/seeds_plan{x}" for x in (".md", ".json", "_provenance.json")], 5, clean=False),
        # the tables left to a cluster, priced with the collected lines, beside their SLURM commands (studies/cluster.py)
        Step("cluster_jobs", [[sys.executable, "-m", "studies.cluster", "--out", "results/studies"]],
             [f"yade_cases/tables/{t}.table" for t in cluster.stems()]
             # cluster.inputs(), less the carried lines' packs (there are none once every line is collected; a
             # price they moved is redone with the next collection)
             + [f"results/studies/*/runs/*/{f}" for f in ("line.json", "history.csv")], [],
             [f"results/studies/cluster_jobs{x}" for x in (".md", ".json", "_provenance.json")], 5, clean=False),
    ]
    if full:
        out += [
            *study("seed2_reduced", "biaxial.py", [LIB2D], 420),
            *study("seed1_reduced", "direct_shear.py", [SEA], 1200),
            # the paper-scale studies at the converged settings (issue 13): cluster jobs (README's prices)
            # (hours on 2 cores: results/studies/cluster_jobs.md's core-hours / 2)
            *study("seed2_paper", "biaxial.py", [LIB2D], 200 * 3600),
            # the same lines in the periodic cell, where the critical-state values come from (analysis/scenes.py)
            *study("seed2_paper", "periodic_biaxial.py", [LIB2D], 165 * 3600, name="seed2_paper_periodic_biaxial"),
            *study("seed1_direct_shear", "direct_shear.py",
                   [SEA, "results/clumps/library_3d/river/*.npz"], 1275 * 3600),
            # the converged-results series run in chunks whose outputs are committed (studies/chunks.py): a
            # stopped workflow, or another session, continues with the lines not yet collected
            Step("size_2d", [["scripts/study-chunk", "yade_cases/tables/size_2d.table", "yade_cases/biaxial.py",
                              "--until-done"]], ["yade_cases/tables/size_2d.table", LIB2D], [],
                 ["results/studies/size_2d"], 15 * 3600, clean=False),  # about 30 core-hours (README)
            # the 3D series (spheres and sea clumps): about 50 core-hours (README)
            Step("size_3d", [["scripts/study-chunk", "yade_cases/tables/size_3d.table", "yade_cases/biaxial.py",
                              "--until-done"]], ["yade_cases/tables/size_3d.table", SEA], [],
                 ["results/studies/size_3d"], 25 * 3600, clean=False),
            # the periodic cell's pairs of size_2d's n = 800 and 1600 walled runs (issue 13; docs/methods.md#941-periodic-cell)
            Step("walls_vs_periodic", [["scripts/study-chunk", "yade_cases/tables/walls_vs_periodic.table",
                                        "yade_cases/periodic_biaxial.py", "--until-done"]],
                 ["yade_cases/tables/walls_vs_periodic.table", LIB2D], [], ["results/studies/walls_vs_periodic"],
                 WALLS_VS_PERIODIC_H * 3600, clean=False),
            # is 40 % long enough: size_2d's n = 800 and 1600 rhombus lines to 60 % (1.79 times a 40 % run, the
            # loading in true strain: 3 x (2700 + 7100) s x 1.79 / 2 cores), judged at 40 and 60 % (analysis/strain_length.py)
            Step("strain_length", [["scripts/study-chunk", "yade_cases/tables/strain_length.table",
                                    "yade_cases/biaxial.py", "--until-done"]],
                 ["yade_cases/tables/strain_length.table", LIB2D], [], ["results/studies/strain_length"],
                 7.3 * 3600, clean=False),
            # and in the periodic cell: seed2_paper's rhombus runs there taken on from 40 to 60 % (continues: a copy of
            # each finished run goes on; 0.79 of a 40 % run each, the true strain: 6 x 0.79 x 76 min / 2 cores, 41 min measured each)
            Step("strain_length_periodic", [["scripts/study-chunk", "yade_cases/tables/strain_length_periodic.table",
                                             "yade_cases/periodic_biaxial.py", "--until-done"]],
                 ["yade_cases/tables/strain_length_periodic.table", LIB2D], [], ["results/studies/strain_length_periodic"],
                 3 * 3600, clean=False),
            # the loading rate where the critical state holds: size_2d's n = 1600 discs again at I = 5e-4 and 1e-4, the
            # same prepared samples, and a fourth sample at all three rates (measured on one core: 9-10 min a 5e-4
            # line, 38-57 min a 1e-4 line, about 50 min a 2e-4 one: about 4.6 core-hours; /2 cores), judged with
            # the size series' 2e-4: against the slowest rate, and 5e-4 against 2e-4 alone
            Step("rate_2d", [["scripts/study-chunk", "yade_cases/tables/rate_2d.table", "yade_cases/biaxial.py",
                              "--until-done"]], ["yade_cases/tables/rate_2d.table", LIB2D], [], ["results/studies/rate_2d"],
                 2.3 * 3600, clean=False),
            Step("rate_at_1600", [[sys.executable, "-m", "analysis.rate", "--runs", *RATE_SERIES, "--particles", "1600",
                                   "--out", "results/studies/rate_2d/rate"],
                                  [sys.executable, "-m", "analysis.rate", "--runs", *RATE_SERIES, "--particles", "1600",
                                   "--rates", "2e-4", "5e-4", "--out", "results/studies/rate_2d/rate_2e-4_5e-4"]],
                 list(RATE_SERIES), [], ["results/studies/rate_2d/rate", "results/studies/rate_2d/rate_2e-4_5e-4"], 5,
                 clean=False),
            # which scene gives the critical-state values: the pairs run by run (analysis/scenes.py)
            Step("walls_against_cell", [[sys.executable, "-m", "analysis.scenes", "results/studies/size_2d/runs",
                                         "results/studies/walls_vs_periodic/runs", "--labels", "walls", "cell",
                                         "--out", "results/studies/walls_vs_periodic"]],
                 ["results/studies/size_2d/runs", "results/studies/walls_vs_periodic/runs"], [],
                 [f"results/studies/walls_vs_periodic/{x}" for x in ("scenes.csv", "scenes.md", "scenes.json",
                                                                     "fig_scenes.png", "scenes_provenance.json")],
                 10, clean=False),
            # the periodic cell's size series over the studies that ran it: walls_vs_periodic's 800 and 1600, the
            # paper table's 2000, its rhombus samples at 60 % where taken on (analysis/size.py over the run folders)
            # and the seeds its scatter asks for at the paper size (one series: the folders joined by a comma)
            Step("size_2d_periodic", [[sys.executable, "-m", "analysis.size", *CELL_SIZE_SERIES,
                                       "--out", "results/studies/size_2d_periodic"],
                                      [sys.executable, "-m", "analysis.seeds", ",".join(CELL_SIZE_SERIES), "--at", "2000",
                                       "--half-width", "1", "--out", "results/studies/size_2d_periodic"],
                                      # and each size judged on its seeds' mean curves (analysis/ensemble.py)
                                      [sys.executable, "-m", "analysis.ensemble", ",".join(CELL_SIZE_SERIES),
                                       "--out", "results/studies/size_2d_periodic"]],
                 list(CELL_SIZE_SERIES), [], ["results/studies/size_2d_periodic"], 10, clean=False),
            Step("convergence", [["scripts/convergence-study"]], [LIB2D, OUTLINES],
                 [], ["results/numerics/error_vs_runtime.csv"],
                 3600, clean=False),
            Step("convergence_paired", [["scripts/convergence-study", "--paired", "--knobs", "time_step,loading_rate"]],
                 [LIB2D], [], ["results/numerics/paired/error_vs_runtime.csv"],
                 1500, clean=False),
            # the rotations' inertia (docs/methods.md, section 12), its own folder
            Step("convergence_paired_inertia", [["scripts/convergence-study", "--paired", "--knobs", "rotational_inertia",
                                                 "--out", "results/numerics/paired_inertia"]],
                 [LIB2D], [], ["results/numerics/paired_inertia/error_vs_runtime.csv"], 420, clean=False),
            Step("stability", [["scripts/stability-check"]], [LIB2D], [],
                 ["results/numerics/stability.csv"], 1800, clean=False),
        ]
    # each paper-scale cell's best committed evidence, after every study (studies/grid.py)
    out.append(Step("grid", [[sys.executable, "-m", "studies.grid", "--out", "results/studies"]],
                    [f"yade_cases/tables/{t}.table" for t in grid.GRID]
                    + [f"results/studies/*/runs/*/{f}.json" for f in ("params", "summary")]
                    + ["results/studies/*/scenes.json", "results/studies/*/size.json"], [],
                    [f"results/studies/grid{x}" for x in (".md", ".json", "_provenance.json")], 5, clean=False))
    out.append(Step("report", [[sys.executable, "-m", "analysis.report", "--out", "results/REPORT.md"]],
                    ["results/characterize_2d", "results/seed2_shapes", "results/clumps", "results/synthesis",
                     "results/studies", "results/numerics"], [], ["results/REPORT.md"], 5, clean=False))
    return out


def _files(root: Path, pattern: str):
    for path in sorted(root.glob(pattern)) if any(c in pattern for c in "*?[") else [root / pattern]:
        if path.is_dir():
            yield from sorted(p for p in path.rglob("*") if p.is_file() and "__pycache__" not in p.parts
                              and p.name not in DERIVED)
        elif path.is_file():
            yield path


def digest(paths: list[str], root: Path) -> str:
    """SHA-256 over the relative names and contents of files, folders and glob patterns (relative
    to ``root``, or absolute; missing ones count as missing; :data:`DERIVED` files are left out)."""
    h = hashlib.sha256()
    for p in paths:
        found = False
        for f in _files(root, p):
            found = True
            h.update(str(f.relative_to(root) if f.is_relative_to(root) else f).encode() + b"\0")
            with open(f, "rb") as fh:
                for block in iter(lambda: fh.read(1 << 20), b""):
                    h.update(block)
        if not found:
            h.update(f"missing {p}\n".encode())
    return h.hexdigest()


def step_code(step: Step, root: Path | None = None) -> list[str]:
    """The code a step's result depends on: each command's script, the modules it runs and their
    import closure (:func:`shapes.records.code.command_code`), plus the step's own ``code``."""
    root = root or REPO
    return sorted(set(step.code).union(*(project_code.command_code(c, root) for c in step.commands)))


def key(step: Step, runs: Path, root: Path | None = None) -> str:
    """The step's cache key: its commands, environment, inputs' and code's contents."""
    root = root or REPO
    words = json.dumps([step.commands, step.env]).replace(str(runs), "{runs}")
    inputs = [p.replace("{runs}", str(runs)) for p in step.inputs]
    return hashlib.sha256("\n".join([words, digest(inputs, root), digest(step_code(step, root), root)]).encode()).hexdigest()


class Stamps:
    """What the previous runs of each step left: key, state (started/done), duration."""

    def __init__(self, folder: Path):
        self.folder = folder

    def get(self, name: str) -> dict:
        p = self.folder / f"{name}.json"
        return json.loads(p.read_text()) if p.is_file() else {}

    def put(self, name: str, **data):
        self.folder.mkdir(parents=True, exist_ok=True)
        tmp = self.folder / f".{name}.json.tmp"
        tmp.write_text(json.dumps(data, indent=1))
        os.replace(tmp, self.folder / f"{name}.json")


def _last_progress(log: Path) -> str:
    """The newest progress line of a run's log (stage, strain, stress ratio, ETA), or ''."""
    try:
        lines = [ln for ln in log.read_text(errors="replace").splitlines() if ln.startswith("[")]
    except OSError:
        return ""
    return lines[-1] if lines else ""


def _watch(table: Path, scene: str, runs: Path, stop: threading.Event, t0: float, every: float = 15.0):
    """Every ``every`` s: runs done out of the table's (in ``scene``, below the runs root ``runs``),
    and the newest line of each running one's log."""
    total = len(launcher.table_lines(table))
    folder, logs = paths.table_runs(table, scene, runs), paths.table_logs(table, scene, runs)
    while not stop.wait(every):
        dirs = sorted(d for d in folder.iterdir() if d.is_dir()) if folder.is_dir() else []
        done = [d for d in dirs if (d / "summary.json").is_file() and '"done"' in (d / "summary.json").read_text()]
        print(f"[reproduce] {folder.name}: {len(done)}/{total} runs done, {time.monotonic() - t0:.0f} s in this step",
              file=sys.stderr, flush=True)
        for d in dirs:
            if d not in done and (line := _last_progress(logs / f"{d.name}.log")):
                print(f"[reproduce]   {line}", file=sys.stderr, flush=True)


def set_aside(path: Path, stale_root: Path) -> None:
    """Move a step's old output out of the way, to ``stale_root`` (``runs/.reproduce/stale/``, never
    under ``results/``) at its repository-relative path, replacing an older one there: a step that
    reruns starts clean, nothing already computed is deleted by it, and ``git status`` stays clean."""
    if not path.exists():
        return
    stale = stale_root / (path.relative_to(REPO) if REPO in path.parents else path.name)
    if stale.is_dir():
        shutil.rmtree(stale)
    elif stale.exists():
        stale.unlink()
    stale.parent.mkdir(parents=True, exist_ok=True)
    shutil.move(path, stale)  # RUNS_ROOT may be on another file system
    print(f"[reproduce] kept the previous {path.name} as {stale}", file=sys.stderr, flush=True)


def run_step(step: Step, runs: Path, root: Path | None = None) -> None:
    """Run a step's commands at once; raise with the failing command's words if one fails."""
    root = root or REPO
    env = {**os.environ, "RUNS_ROOT": str(runs), **step.env}
    procs = [(c, subprocess.Popen([w.replace("{runs}", str(runs)) for w in c], cwd=root, env=env)) for c in step.commands]
    stop, t0 = threading.Event(), time.monotonic()
    if step.watch:
        table, scene = step.watch
        threading.Thread(target=_watch, args=(root / table, scene, runs, stop, t0), daemon=True).start()
    def forward(signum, frame):  # a killed workflow stops its commands (a chunk then stops its batch) and waits
        for _, p in procs:
            if p.poll() is None:
                p.send_signal(signum)
    previous = signal.signal(signal.SIGTERM, forward)
    try:
        codes = [(c, p.wait()) for c, p in procs]
    except KeyboardInterrupt:  # Ctrl-C reached the commands too (one process group): let them stop cleanly
        for _, p in procs:
            p.wait()
        raise
    finally:
        signal.signal(signal.SIGTERM, previous)
        stop.set()
    bad = [(c, rc) for c, rc in codes if rc != 0]
    if bad:
        raise RuntimeError("; ".join(f"`{' '.join(c)}` exited with {rc}" for c, rc in bad))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="scripts/reproduce", description=__doc__.splitlines()[0])
    ap.add_argument("--full", action="store_true", help="also the reduced and paper-scale studies and the numerics (hours)")
    ap.add_argument("--force", action="append", default=[], metavar="STEP", help="rerun STEP even if cached (repeatable)")
    ap.add_argument("--adopt", action="append", default=[], metavar="STEP",
                    help="take STEP's present outputs as done (e.g. run folders collected from a cluster)")
    ap.add_argument("--list", action="store_true", help="list the steps and whether each is cached, run nothing")
    a = ap.parse_args(argv)
    mode = "full" if a.full else "quick"
    runs = paths.runs_root()
    todo = steps(a.full)
    names = [s.name for s in todo]
    unknown = [f for f in a.force + a.adopt if f not in names]
    if unknown:
        ap.error(f"--force/--adopt {unknown[0]}: no such step; the steps are: {', '.join(names)}")
    stamps = Stamps(runs / ".reproduce" / mode)
    t0 = time.monotonic()
    for k, step in enumerate(todo, 1):
        kk = key(step, runs)
        old = stamps.get(step.name)
        outs = [Path(o.replace("{runs}", str(runs))) for o in step.outputs]
        cached = old.get("key") == kk and old.get("state") == "done" and all((REPO / o).exists() for o in outs)
        remaining = sum(stamps.get(s.name).get("seconds", s.estimate) for s in todo[k - 1:])
        tag = f"[reproduce {time.monotonic() - t0:5.0f} s] {k}/{len(todo)} {step.name}"
        if a.list:
            print(f"{tag}: {'cached' if cached else 'to run'}")
            continue
        if cached and step.name not in a.force:
            print(f"{tag}: cached", file=sys.stderr, flush=True)
            continue
        if step.name in a.adopt:
            if not all((REPO / o).exists() for o in outs):
                print(f"[reproduce] --adopt {step.name}: its outputs {[str(o) for o in outs]} are not all there",
                      file=sys.stderr)
                return 2
            stamps.put(step.name, key=kk, state="done", seconds=old.get("seconds", step.estimate), adopted=True)
            print(f"{tag}: adopted as it is", file=sys.stderr, flush=True)
            continue
        print(f"{tag}: running (about {stamps.get(step.name).get('seconds', step.estimate):.0f} s; "
              f"ETA of the rest {remaining:.0f} s)", file=sys.stderr, flush=True)
        if step.clean and (old.get("key") != kk or step.name in a.force):  # no stale runs or files
            for o in outs:
                set_aside(REPO / o, runs / ".reproduce" / "stale")
        stamps.put(step.name, key=kk, state="started")
        ts = time.monotonic()
        try:
            run_step(step, runs)
        except RuntimeError as e:
            print(f"[reproduce] step {step.name} failed: {e}. Its finished work is kept; fix the cause and run "
                  f"scripts/reproduce{' --full' if a.full else ''} again to resume.", file=sys.stderr)
            return 1
        stamps.put(step.name, key=kk, state="done", seconds=time.monotonic() - ts)  # the inputs it ran on
    if not a.list:
        print(f"[reproduce {time.monotonic() - t0:5.0f} s] done: see results/REPORT.md", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
