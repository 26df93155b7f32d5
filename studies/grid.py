"""The headline grid: one row per cell of the paper-scale tables with the best evidence there is
for it, ``python -m studies.grid [--out DIR]``.

The cells are those of :data:`GRID`'s tables: seed 2's eight shapes at its five confining pressures
(``seed2_paper.table``), seed 1's populations at its three normal stresses (``seed1_direct_shear.table``)
and the 3D reference cells (``size_3d.table``). A cell is (shape, stress, dimension) and, for a biaxial
table, its inertial number: a run is evidence for it when its ``params.json`` says so, never its
folder's name. The evidence is searched in every collected study (``results/studies/<study>/runs``,
committed: a paper-scale table's runs made on a cluster count once ``scripts/study-chunk`` has
collected them there), per scene (the walls and the periodic cell are two rows), and pooled over seeds only within one study
and one sample size (:func:`analysis.headline.cells`: the runs of two studies may be one sample
loaded twice). The evidence kept is the largest sample size with at least :data:`MIN_SEEDS` seeds,
else the largest there is; the row carries its size verdict from that study's ``size.json``
(:func:`analysis.size.verdict`), or from a series of the same scene over several studies with more
sizes that holds the row's (:func:`size_verdict`). A cell with no run is listed with the table lines that would run it.

Writes ``grid.md``, ``grid.json`` and ``grid_provenance.json`` (default ``results/studies/``); the
report (:mod:`analysis.report`) shows the table first among the studies.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from analysis import headline, intervals, runs, size
from shapes import records
from yade_cases import params, table as tables

#: Where the tables and the collected studies are.
TABLES = records.REPO / "yade_cases" / "tables"
STUDIES = records.REPO / "results" / "studies"

#: table stem -> (what its cells are, the scenes whose runs are evidence for them, in the rows' order)
GRID = {
    "seed2_paper": ("seed 2: eight 2D shapes x five confining pressures (biaxial)", ("biaxial", "periodic_biaxial")),
    "seed1_direct_shear": ("seed 1: spheres, sea and river sand x three normal stresses (direct shear)",
                           ("direct_shear",)),
    "size_3d": ("3D reference: spheres and sea clumps at 1.6 MPa (biaxial)", ("biaxial",)),
}
#: The seeds a cell's evidence needs before a larger sample size with fewer is preferred to it (the
#: issue's minimum per table cell).
MIN_SEEDS = 3


def cell_of(line: dict) -> dict:
    """A table line's grid cell: ``shape`` (:func:`yade_cases.params.shape_name` of its templates),
    ``stress_pa`` (sigma_3, or sigma_n for a direct shear), ``dim`` (a direct shear is 3D) and
    ``inertial`` (None where the line does not set it)."""
    shear = "sigma_n" in line
    return {"shape": params.shape_name(str(line.get("templates", "spheres"))),
            "stress_pa": float(line["sigma_n" if shear else "sigma3"]),
            "dim": 3 if shear else int(line.get("dim", 2)),
            "inertial": None if shear or "inertial" not in line else float(line["inertial"])}


def cells_of(path: Path) -> list[dict]:
    """The grid cells of a table, in the order of their first line, each with its ``lines``."""
    out: dict[tuple, dict] = {}
    for ln in tables.read_all(path):
        c = cell_of(ln)
        out.setdefault(tuple(c.values()), {**c, "lines": []})["lines"].append(ln["line"])
    return list(out.values())


def matches(run: dict, cell: dict, scene: str) -> bool:
    """Whether a finished run (:func:`analysis.runs.load`) is evidence for ``cell`` in ``scene``."""
    p = run["params"]
    return (run["summary"].get("status") == "done" and p.get("scene") == scene and p.get("shape") == cell["shape"]
            and math.isclose(float(p.get("confining_stress_pa", math.nan)), cell["stress_pa"])
            and int(p.get("dim", 3 if scene == "direct_shear" else 2)) == cell["dim"]
            and (cell["inertial"] is None or math.isclose(float(p.get("inertial", math.nan)), cell["inertial"])))


def best(candidates: list[tuple[str, dict]]) -> tuple[str, dict] | None:
    """The evidence kept among (study, :func:`analysis.headline.cells` row) pairs: the largest
    sample size with at least :data:`MIN_SEEDS` runs, else the largest; then more runs; then more
    runs that met the critical-state criterion (the same samples loaded longer); then the study's
    name (a stable order). None when there is none."""
    def key(sc):
        study, row = sc
        n = int(row["particles"] or 0)
        return (row["runs"] >= MIN_SEEDS, n, row["runs"], row["critical_runs"], study)
    return max(candidates, key=key) if candidates else None


def critical_elsewhere(candidates: list[tuple[str, dict]], kept: tuple[str, dict]) -> dict | None:
    """Where the kept evidence has fewer than two runs that met the critical-state criterion (no
    interval), the evidence of another study of the cell where at least two did (the largest sample size, then
    more runs met: another size, or the same samples loaded longer):
    ``study``, ``particles``, ``runs``, ``critical_runs``, ``critical_mean``, ``critical_half_width``;
    None when the kept evidence has its interval or no other has one."""
    if kept[1]["critical_runs"] >= 2:
        return None
    other = [(st, r) for st, r in candidates if r["critical_runs"] >= 2]
    if not other:
        return None
    st, r = max(other, key=lambda sc: (int(sc[1]["particles"] or 0), sc[1]["critical_runs"], sc[0]))
    return {"study": st, **{k: r[k] for k in ("particles", "runs", "critical_runs", "critical_mean", "critical_half_width")}}


def size_verdict(studies: Path, study: str, cell: dict, scene: str, particles: int) -> str:
    """The size verdict of a row (:func:`analysis.size.verdict` and its extrapolation): from the
    size series with the most sizes that holds the row's ``particles``, its study's own
    ``size.json`` or a series of the same ``scene`` over several studies' runs (such as
    ``size_2d_periodic``), which the verdict then names; ``""`` when none has the cell."""
    found = []
    for f in sorted(Path(studies).glob("*/size.json")):
        own = f.parent.name == study
        for c in json.loads(f.read_text()):
            sizes = [int(x["particles"]) for x in c["peak_friction_deg"]["cells"]]
            if (c["shape"] == cell["shape"] and math.isclose(c["confining_stress_pa"], cell["stress_pa"])
                    and (cell["inertial"] is None or math.isclose(c.get("inertial", -1.0), cell["inertial"]))
                    and (own or (c.get("scene") == scene and particles in sizes))):
                found.append(((len(sizes), own), f.parent.name, c))
    if not found:
        return ""
    _, folder, c = max(found, key=lambda x: x[0])
    text = size.verdict(c) + (f"; {inf}" if (inf := size.at_infinity(c)) else "")
    return text if folder == study else f"{text} ([{folder}]({folder}/size.md))"


def mean_curves_verdict(studies: Path, study: str, cell: dict, scene: str, particles: int) -> dict | None:
    """The kept evidence's critical state on its seeds' mean curves (:mod:`analysis.ensemble`, the
    study's ``ensemble.json``): ``reached``, ``seeds``, ``mean`` and ``half_width`` (degrees: the
    seeds' angles over the mean's critical window, or its end window when not reached); None where
    the study has no such cell (fewer than two seeds)."""
    f = Path(studies) / study / "ensemble.json"
    if not f.is_file():
        return None
    for c in json.loads(f.read_text())["cells"]:
        if (c["scene"] == scene and c["shape"] == cell["shape"] and math.isclose(c["confining_stress_pa"], cell["stress_pa"])
                and int(c["particles"]) == particles
                and (cell["inertial"] is None or math.isclose(c["inertial"], cell["inertial"]))):
            return {"reached": c["reached"], "seeds": c["seeds"], "mean": c["angle"]["mean"],
                    "half_width": c["angle"]["half_width"]}
    return None


def scene_verdicts(studies: Path = STUDIES) -> dict[tuple[str, float], dict]:
    """Which scene gives each (shape, confining stress in Pa)'s critical-state values, from every
    study's ``scenes.json`` (:func:`analysis.scenes.verdict`): the decided verdict at the largest
    sample size (``neither`` and ``undecided`` decide nothing), as ``verdict`` (a scene's label),
    ``particles``, ``pairs`` and ``study``."""
    out: dict[tuple[str, float], dict] = {}
    for f in sorted(Path(studies).glob("*/scenes.json")):
        for c in json.loads(f.read_text())["cells"]:
            if c["verdict"] in ("neither", "undecided"):
                continue
            key = (c["shape"], float(c["confining_stress_pa"]))
            if key not in out or int(c["particles"]) > out[key]["particles"]:
                out[key] = {"verdict": c["verdict"], "particles": int(c["particles"]), "pairs": c["pairs"],
                            "study": f.parent.name}
    return out


def grid(grid_tables: dict = GRID, tables_dir: Path = TABLES, studies: Path = STUDIES) -> tuple[list[dict], list[Path]]:
    """The rows of the headline grid, and the run files they were made from.

    Parameters
    ----------
    grid_tables : dict
        As :data:`GRID`.
    tables_dir, studies : pathlib.Path
        Where the tables and the collected studies (``<studies>/<study>/runs``) are.

    Returns
    -------
    rows : list of dict
        Per cell and scene with evidence (one row with ``study`` None for a cell without): ``table``,
        ``shape``, ``stress_kpa``, ``dim``, ``inertial``, ``lines`` (the table's, SLURM's ``--array``
        syntax), ``scene``, ``study``, and the :func:`analysis.headline.cells` row's ``particles``,
        ``runs``, ``peak_*``, ``critical_*``, ``end_*``, with ``run_inertial`` (the runs' inertial number as
        that row writes it, ``""`` where they did not record it) and ``size`` (the verdict); every row
        has ``critical_from`` (:func:`scene_verdicts` of its shape and stress, None when undecided).
    inputs : list of pathlib.Path
        The tables, every ``scenes.json`` and ``size.json``, and the ``params.json`` and ``summary.json`` of every run loaded.
    """
    found = {p.parent.name: p for p in sorted(Path(studies).glob("*/runs")) if p.is_dir()}
    loaded = {study: runs.load_each(folder)[0] for study, folder in found.items()}
    inputs = [Path(tables_dir) / f"{stem}.table" for stem in grid_tables] + sorted(Path(studies).glob("*/scenes.json"))
    inputs += sorted(Path(studies).glob("*/size.json")) + sorted(Path(studies).glob("*/ensemble.json"))
    verdicts = scene_verdicts(studies)
    inputs += [found[s] / r["name"] / f for s, rs in loaded.items() for r in rs for f in ("params.json", "summary.json")]
    rows = []
    for stem, (_, scenes) in grid_tables.items():
        for cell in cells_of(Path(tables_dir) / f"{stem}.table"):
            head = {"table": stem, "shape": cell["shape"], "stress_kpa": cell["stress_pa"] / 1e3, "dim": cell["dim"],
                    "inertial": cell["inertial"], "lines": tables.line_ranges(cell["lines"]),
                    "critical_from": verdicts.get((cell["shape"], cell["stress_pa"]))}
            before = len(rows)
            for scene in scenes:
                candidates = [(study, row) for study, rs in loaded.items()
                              for row in headline.cells([r for r in rs if matches(r, cell, scene)])]
                if (b := best(candidates)) is not None:
                    study, row = b
                    rows.append({**head, "scene": scene, "study": study,
                                 **{k: v for k, v in row.items() if k not in ("shape", "confining_stress_pa", "inertial")},
                                 "run_inertial": row["inertial"], "size": size_verdict(studies, study, cell, scene, int(row["particles"])),
                                 "critical_elsewhere": critical_elsewhere(candidates, b),
                                 "mean_curves": mean_curves_verdict(studies, study, cell, scene, int(row["particles"]))})
            if len(rows) == before:
                rows.append({**head, "scene": None, "study": None})
    return rows, inputs


def evidence_count(rows: list[dict]) -> tuple[int, int]:
    """(cells with evidence in some scene, cells) among ``rows`` of :func:`grid`."""
    cells = {(r["table"], r["shape"], r["stress_kpa"]) for r in rows}
    return len({(r["table"], r["shape"], r["stress_kpa"]) for r in rows if r["study"]}), len(cells)


def curves(m: dict | None) -> str:
    """A row's :func:`mean_curves_verdict` as a cell: critical angle, or the end window's, +- 95 %."""
    if not m:
        return "-"
    what = "critical" if m["reached"] else "not critical, end window"
    return f"{what} {intervals.pm(m['mean'], m['half_width'])} [{m['seeds']}]"


def markdown(rows: list[dict], grid_tables: dict = GRID) -> str:
    """The grid as Markdown: one table per grid table, angle +- 95 % half-width."""
    fmt = intervals.pm
    out = ["# Headline grid", "",
           "Each cell of the paper-scale tables with the best evidence committed for it (`python -m studies.grid`): "
           f"the largest sample size with at least {MIN_SEEDS} seeds in one study, else the largest there is; "
           "mean over the seeds +- the 95 % t-interval's half-width (no interval from one seed); the critical "
           "angle over the runs that met the criterion (how many of the seeds in brackets), the end window's "
           "angle beside it, never called critical; where fewer than two seeds met the criterion, another study's "
           "evidence where at least two did follows (the largest size; it may be the same samples loaded longer). Size: the verdict of that study's size series (`size.md`). "
           "A cell without a run here lists its table lines, which `sbatch --array=LINES scripts/slurm-array "
           "TABLE SCENE` runs on a cluster (`cluster_jobs.md`). Critical from: the scene whose critical-state values "
           "the cell takes, where a walls-against-cell comparison decided it (`scenes.md`, at its largest decided size "
           "and its number of pairs). Seeds' mean curves: the same criterion applied to the mean of the kept "
           "seeds' curves (`ensemble.md`, analysis/ensemble.py), whose fluctuations are about 1/sqrt(seeds) of one "
           "run's; where it holds, each seed's angle over the mean's critical window, +- 95 %: evidence beside the runs' "
           "own verdicts, not in their place. The quick and reduced studies (one seed a cell, their run "
           "folders not committed) are not evidence here: their `summary.csv` files have their values.", ""]
    for stem, (what, _) in grid_tables.items():
        mine = [r for r in rows if r["table"] == stem]
        out += [f"## {what}", "", f"`yade_cases/tables/{stem}.table`: {'{} of {}'.format(*evidence_count(mine))} "
                "cells with evidence.", "",
                "| shape | stress (kPa) | scene | evidence | particles | I | seeds | peak (deg) | "
                "critical (deg) [met] | end window (deg) | seeds' mean curves (deg) | size | critical from | table lines |",
                "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
        for r in mine:
            i = r.get("run_inertial") or ("" if r["inertial"] is None else f"{r['inertial']:g}")
            v = r["critical_from"]
            src = f"{v['verdict']} ([{v['study']}]({v['study']}/scenes.md), {v['particles']}, {v['pairs']} pairs)" if v else "-"
            if not r["study"]:
                out.append(f"| {r['shape']} | {r['stress_kpa']:g} | - | not run here | | {i} | 0 | | | | | | {src} | "
                           f"{r['lines']} |")
                continue
            out.append(f"| {r['shape']} | {r['stress_kpa']:g} | {r['scene']} | [{r['study']}]({r['study']}/headline.md) | "
                       f"{r['particles']} | {i} | {r['runs']} | "
                       f"{fmt(r['peak_mean'], r['peak_half_width'])} | "
                       f"{fmt(r['critical_mean'], r['critical_half_width'])} [{r['critical_runs']} of {r['runs']}]"
                       + (f"; at {e['particles']} ({e['study']}): {fmt(e['critical_mean'], e['critical_half_width'])} "
                          f"[{e['critical_runs']} of {e['runs']}]" if (e := r.get("critical_elsewhere")) else "") + " | "
                       f"{fmt(r['end_mean'], r['end_half_width'])} | {curves(r.get('mean_curves'))} | "
                       f"{r['size'] or '-'} | {src} | {r['lines']} |")
        out.append("")
    return "\n".join(out)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m studies.grid", description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="results/studies", help="folder of grid.{md,json} (default results/studies)")
    a = ap.parse_args(argv)
    rows, inputs = grid()
    out = Path(a.out)
    records.write_json(out / "grid.json", {"min_seeds": MIN_SEEDS, "rows": rows})
    records.write_text(out / "grid.md", markdown(rows))
    records.write_json(out / "grid_provenance.json", records.provenance(inputs, {"tables": list(GRID), "min_seeds": MIN_SEEDS}))
    print("[grid] {} of {} cells with evidence: ".format(*evidence_count(rows)) + str(out / "grid.md"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
