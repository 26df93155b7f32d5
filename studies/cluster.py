"""The study lines this machine does not run, priced for a cluster: ``python -m studies.cluster [--out DIR]``.

For each table of :data:`CLUSTER`: the lines not yet collected (:func:`studies.chunks.status`),
every one for the paper-scale tables, and for the convergence series run here in chunks only
those estimated longer than one chunk (:data:`studies.chunks.CHUNK_HOURS` on one core; they
finish here only over several chunks, where their run folders outlive the session). Their cost in core-hours,
each line whole (a cluster starts it afresh: this machine's checkpoints are not on its file system), by
:func:`studies.chunks.estimate_seconds` with the coefficients of the table's own collected
lines for their templates (shapes), and of its calibration table's for the other templates (the
walled 2D size series for seed 2's table: the same scene at the same rate, stress and length; one
line of the table's own, on a fast day, does not reprice its 143 others), else of its own lines
alone (:func:`studies.chunks.calibrate_each`); the direct-shear tables carry their
own coefficient, :data:`studies.chunks.SHEAR_COST`), the longest line on one core, and the one
SLURM command that runs them (:func:`yade_cases.table.sbatch_command`; a table run in a second scene,
such as seed 2's paper table in the periodic cell, is an entry of its own, :class:`Job`). Writes
``cluster_jobs.md``, ``cluster_jobs.json`` and ``cluster_jobs_provenance.json`` (default
``results/studies/``); the report (:mod:`analysis.report`) shows them beside the headline numbers
they would narrow.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import NamedTuple

from shapes import records
from studies import carry, chunks
from yade_cases import table as tables

#: Where the tables are.
TABLES = records.REPO / "yade_cases" / "tables"


class Job(NamedTuple):
    """One entry of :data:`CLUSTER`: a table run in one scene."""
    scene: str
    #: the table whose collected lines price this one while it has none of its own (or None)
    calibration: str | None
    purpose: str
    #: the lines it sends: "all" those left, or "long" ones only, those longer than one chunk
    which: str
    #: the table's stem when it is not the entry's name: a table's second scene, whose collected runs
    #: are in ``results/studies/<stem>_<scene's stem>`` (:func:`studies.chunks.other_scenes`; its run
    #: folders are apart anyway, ``$RUNS_ROOT/<scene>/<table>``: :func:`shapes.records.table_runs`)
    table: str | None = None


#: results folder's name (the table's stem, or ``<stem>_<scene's stem>`` for its second scene) -> :class:`Job`
CLUSTER = {
    "seed2_paper": Job("yade_cases/biaxial.py", "size_2d",
                       "seed 2 at paper scale: the eight shapes at the five pressures, three seeds (five at 1.6 MPa), "
                       "2000 particles", "all"),
    "seed2_paper_periodic_biaxial": Job("yade_cases/periodic_biaxial.py", "walls_vs_periodic",
                                        "seed 2 at paper scale in the periodic cell, where the critical-state values "
                                        "come from (analysis/scenes.py): the same lines", "all", table="seed2_paper"),
    "seed1_direct_shear": Job("yade_cases/direct_shear.py", None,
                              "seed 1 at paper scale: spheres, sea and river sand at 50, 100, 200 kPa, three seeds, "
                              "box 40 x 40 x 16 d50", "all"),
    "shear_box_size": Job("yade_cases/direct_shear.py", None,
                          "the direct-shear box that converges: L = 16-40 d50, spheres and sea sand, three seeds", "all"),
    "size_2d": Job("yade_cases/biaxial.py", None, "the 2D size series' lines longer than a chunk", "long"),
    "size_3d": Job("yade_cases/biaxial.py", None, "the 3D size series' lines longer than a chunk", "long"),
    "strain_length": Job("yade_cases/biaxial.py", "size_2d",
                         "is 40 % long enough: the rhombus at 1600 to 60 %, judged at 40 and 60 %: lines longer than a "
                         "chunk", "long"),
    "rate_2d": Job("yade_cases/biaxial.py", "size_2d",
                   "the loading rate where the critical state holds (discs at 1600, I = 5e-4 and 1e-4): lines longer "
                   "than a chunk", "long"),
    "walls_vs_periodic": Job("yade_cases/periodic_biaxial.py", None,
                             "the periodic cell's pairs of the walled runs: lines longer than a chunk", "long"),
}


def table_of(name: str, cluster: dict = CLUSTER) -> str:
    """The table stem of a :data:`CLUSTER` entry."""
    return Job(*cluster[name]).table or name


def stems(cluster: dict = CLUSTER) -> list[str]:
    """The stems of the tables ``cluster`` prices and of those that calibrate them."""
    return sorted({table_of(k, cluster) for k in cluster} | {c for v in cluster.values() if (c := Job(*v).calibration)})


def _results(name: str, results_dir: Path | None) -> Path:
    return chunks.results_folder(name, Path(results_dir) / name if results_dir else None)


def price(stem: str, cluster: dict = CLUSTER, tables_dir: Path = TABLES, results_dir: Path | None = None) -> dict:
    """One table's lines for the cluster, their core-hours, longest line and SLURM command.

    Parameters
    ----------
    stem : str
        A key of ``cluster``: the results folder's name, the table's stem (``<tables_dir>/<stem>.table``)
        unless its :class:`Job` names another.
    cluster : dict
        As :data:`CLUSTER`: whether the table sends every line left or only those longer than a chunk.
    tables_dir, results_dir : pathlib.Path
        Where the tables are, and the folder of their collected runs (``<results_dir>/<stem>/runs``;
        default ``results/studies``).

    Returns
    -------
    dict
        ``lines`` (the whole table), ``lines_for_cluster`` and ``lines_left_here`` (left, not sent),
        ``core_hours``, ``core_hours_range`` (the lines priced at the smallest and the largest
        measured / estimated ratio of the lines that price them, over its median:
        :func:`studies.chunks.estimate_range`; None where a template's price has no such spread),
        ``longest_line`` and ``longest_hours``, ``priced_with`` and ``command`` (None when no line
        is sent).
    """
    scene, calibration, purpose, which, _ = Job(*cluster[stem])
    calib_done: list = []
    path = Path(tables_dir) / f"{table_of(stem, cluster)}.table"
    done, todo, cost = chunks.status(path, _results(stem, results_dir), Path(scene).stem)
    carried = sum(1 for ln in todo if chunks.carried_progress(_results(stem, results_dir), ln))
    lines = f"{len(done)} collected" + (f" and {carried} carried" if carried else "") + " lines"
    source = f"{stem}'s {lines}"
    if calibration:
        calib_done, _, calib_cost = chunks.status(Path(tables_dir) / f"{calibration}.table", _results(calibration, results_dir))
        if calib_done:  # a template's own lines price it; the calibration table prices the others (not one
            own = {t: c for t, c in cost.items() if t}  # fast line of the table's for all; none while none is done)
            cost = {**calib_cost, **own}
            source = (f"{stem}'s {lines} for their {len(own)} templates, " if own else "") + \
                f"{calibration}'s {len(calib_done)} collected lines for the rest"
    if not done and not carried and not calib_done:
        source = ("the default coefficients (studies/chunks.py; a direct shear's SHEAR_COST from seed1_reduced's "
                  "six runs)")
    n_left = len(todo)
    # whole lines: a cluster starts them afresh (this machine's checkpoints are not on its file system),
    # and the committed price does not depend on which run folders this machine still has
    hours = [chunks.estimate_seconds(ln, cost) / 3600 for ln in todo]
    if which == "long":  # only what one chunk cannot finish
        keep = [h > chunks.CHUNK_HOURS for h in hours]
        todo, hours = [ln for ln, k in zip(todo, keep) if k], [h for h, k in zip(hours, keep) if k]
    longest = max(range(len(todo)), key=hours.__getitem__) if todo else None
    ranges = [chunks.estimate_range(ln, cost) for ln in todo]
    spread = [round(sum(r[k] for r in ranges) / 3600, 1) for k in (0, 1)] if todo and None not in ranges else None
    return {"table": records.portable_path(path), "scene": scene, "purpose": purpose,
            "lines": len(done) + n_left, "lines_for_cluster": len(todo), "lines_left_here": n_left - len(todo),
            "core_hours": round(sum(hours), 1), "core_hours_range": spread,
            "longest_line": todo[longest]["description"] if todo else None,
            "longest_hours": round(hours[longest], 1) if todo else 0.0, "priced_with": source,
            "command": command(path, scene, [ln["line"] for ln in todo]) if todo else None}


def inputs(cluster: dict = CLUSTER, tables_dir: Path = TABLES, results_dir: Path | None = None) -> list[Path]:
    """What the prices are made of, per table: the table, and its collected lines and their wall
    times (the coefficients), and its carried lines' manifests and histories
    (:func:`studies.chunks.carried_progress`): committed files only, never this machine's run folders."""
    names = sorted(set(cluster) | {c for v in cluster.values() if (c := Job(*v).calibration)})
    return [*(Path(tables_dir) / f"{stem}.table" for stem in stems(cluster)),
            *(p for name in names for sub, files in (("runs", ("line.json", "history.csv")),
                                                     (carry.FOLDER, (carry.MANIFEST, "history.csv")))
              for f in files for p in sorted((_results(name, results_dir) / sub).glob(f"*/{f}")))]


def command(path: Path, scene: str, lines: list[int]) -> str:
    """The sbatch command of a table's ``lines``, with the table's path from the repository's root
    (the folder it is submitted from)."""
    words = tables.sbatch_command(path, scene, lines)
    return " ".join(records.portable_path(w) if w == str(path) else w for w in words)


def markdown(rows: list[dict]) -> str:
    """The table of the cluster jobs, one row per study table."""
    out = ["# Cluster jobs", "",
           "The study lines this machine does not run (`python -m studies.cluster`): every line left of the "
           "paper-scale tables, and the lines of the series run here in chunks that are longer than a session "
           f"({chunks.CHUNK_HOURS:g} h on one core; here they finish only over several chunks, where their run "
           "folders outlive the session). For each: the lines, their cost on one core each (`scripts/study-chunk`'s estimate; in brackets, "
           "the same lines priced at the smallest and the largest ratio of measured to estimated time among the done lines "
           f"that price them, over its median: how far this machine's own prices missed, none with fewer than "
           f"{chunks.SPREAD_LINES} such lines), the "
           "longest line, and the SLURM command that runs them (`RUNS_ROOT` on the shared file system; then "
           "`scripts/reproduce --full --adopt <table>_runs` for a paper-scale table, or `scripts/study-chunk TABLE "
           "SCENE` with that `RUNS_ROOT` for a series, which collects the finished runs at once; a table's second scene "
           "is collected with `scripts/study-chunk TABLE SCENE --out results/studies/<table>_<scene>`; each scene's run "
           "folders are `$RUNS_ROOT/<scene>/<table>/<description>`). A line "
           "longer than the partition's time limit gets SIGTERM 10 min before it (`scripts/slurm-array`'s "
           "`--signal`), checkpoints and ends; the same command submitted again resumes it (and skips the finished "
           "lines).", "",
           "| table (scene) | for | lines for the cluster (of the table's; left here) | core-hours (range) | longest line (h) | "
           "priced with | command |",
           "|---|---|---|---|---|---|---|"]
    for r in rows:
        span = r.get("core_hours_range")
        hours = f"{r['core_hours']:.0f}" + (f" ({span[0]:.0f}-{span[1]:.0f})" if span else " (no range)" if r["command"] else "")
        out.append(f"| `{r['table']}` (`{r['scene']}`) | {r['purpose']} | {r['lines_for_cluster']} of {r['lines']}; "
                   f"{r['lines_left_here']} | {hours} | {r['longest_line'] or '-'} ({r['longest_hours']:.1f}) | "
                   f"{r['priced_with']} | " + (f"`{r['command']}`" if r["command"] else "none") + " |")
    return "\n".join(out) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m studies.cluster", description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="results/studies", help="folder of cluster_jobs.{md,json} (default results/studies)")
    a = ap.parse_args(argv)
    rows = [price(stem) for stem in CLUSTER]
    out = Path(a.out)
    records.write_json(out / "cluster_jobs.json", {"tables": rows})
    records.write_text(out / "cluster_jobs.md", markdown(rows))
    records.write_json(out / "cluster_jobs_provenance.json", records.provenance(inputs(), {"tables": list(CLUSTER)}))
    for r in rows:
        print(f"[cluster] {r['table']}: {r['lines_for_cluster']} of {r['lines']} lines for the cluster"
              + (f" ({r['lines_left_here']} more left here)" if r["lines_left_here"] else "")
              + f", about {r['core_hours']:.0f} "
              f"core-hours (longest {r['longest_hours']:.1f} h)" + (f": {r['command']}" if r["command"] else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
