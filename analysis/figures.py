"""What the figure scripts (``analysis/fig_*.py``) share: loading a study, writing one figure with
its data table, and the manifest that maps figure -> script -> inputs.

Each script is run as ``python -m analysis.fig_NAME RUNS/SCENE/TABLE --out DIR`` (``scripts/figures``
runs them all) and writes ``DIR/fig_NAME.png``, ``DIR/fig_NAME.csv`` (the numbers plotted) and
its entry in ``DIR/manifest.json`` (script, inputs with their SHA-256, outputs). Scripts read
run folders only (``history.csv``, ``summary.json``, ``analysis.csv``/``.json`` from
``scripts/analyze``, snapshots); editing a figure reruns no DEM.

The registry of study figures is the folder itself: each ``analysis/fig_NAME.py`` declares
``SCENES``, the scenes whose studies get it. :func:`figure_scenes` reads them (with :mod:`ast`,
importing nothing), and ``scripts/figures``, the workflow (``scripts/workflow.py``) and the
README's table of figures (:func:`readme_block`) are made from it; adding a figure is adding its
module. ``python -m analysis.figures --names SCENE`` prints the names for a scene.
"""
from __future__ import annotations

import argparse
import ast
import csv
import json
import re
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402,F401  (re-exported for the scripts)
import numpy as np  # noqa: E402

from shapes import records  # noqa: E402

from . import runs, snapshot  # noqa: E402


FOLDER = Path(__file__).resolve().parent
#: Where the README's table of study figures is, between these two lines.
README_MARKERS = ("<!-- study figures: made by python -m analysis.figures --readme README.md -->",
                  "<!-- end of study figures -->")


def figure_scenes(folder: Path = FOLDER) -> dict[str, tuple[str, ...]]:
    """Every study figure and the scenes it applies to.

    Parameters
    ----------
    folder : pathlib.Path
        The folder of the ``fig_*.py`` modules (``analysis/``).

    Returns
    -------
    dict
        Figure name (``curves`` for ``fig_curves.py``) -> its module's ``SCENES``, sorted by name.

    Raises
    ------
    ValueError
        A module without a literal ``SCENES`` tuple (named, with the fix).
    """
    out = {}
    for path in sorted(folder.glob("fig_*.py")):
        tree = ast.parse(path.read_text(), filename=str(path))
        found = [n.value for n in tree.body if isinstance(n, ast.Assign)
                 and any(isinstance(t, ast.Name) and t.id == "SCENES" for t in n.targets)]
        if not found:
            raise ValueError(f"{path.name}: no SCENES; declare the scenes it applies to, e.g. SCENES = (\"biaxial\",)")
        out[path.stem[len("fig_"):]] = tuple(ast.literal_eval(found[0]))
    return out


def figure_names(scene: str, folder: Path = FOLDER) -> list[str]:
    """The figures of a scene's studies (``biaxial``, ``direct_shear``), in name order."""
    names = [k for k, scenes in figure_scenes(folder).items() if scene in scenes]
    if not names:
        raise ValueError(f"no figure applies to scene {scene!r}; the scenes are "
                         f"{sorted({s for v in figure_scenes(folder).values() for s in v})}")
    return names


def scene_of(table_dir: str | Path, only: str | None = None) -> str:
    """The scene that made a table's run folders (``only``: those whose name matches): ``scene`` of a
    run's ``summary.json``, else the ``yade_cases/<scene>.py`` in its provenance record's command;
    raises RunError when neither says."""
    for run in runs.load_table(table_dir, only):
        if run["summary"].get("scene"):
            return run["summary"]["scene"]
        for word in run["provenance"].get("command", []):
            if m := re.search(r"yade_cases/(\w+)\.py$", str(word)):
                return m.group(1)
    raise runs.RunError(f"{table_dir}: the run folders do not say which scene made them; pass --scene")


def readme_block(folder: Path = FOLDER) -> str:
    """The README's table of study figures (between :data:`README_MARKERS`), from :func:`figure_scenes`."""
    lines = [README_MARKERS[0], "| figure | scenes | what it shows |", "|---|---|---|"]
    for name, scenes in figure_scenes(folder).items():
        doc = " ".join((ast.get_docstring(ast.parse((folder / f"fig_{name}.py").read_text())) or "").split())
        lines.append(f"| `fig_{name}.png` (`analysis/fig_{name}.py`) | {', '.join(scenes)} | {doc.replace('<', '&lt;')} |")
    return "\n".join(lines + [README_MARKERS[1]])


def write_readme_block(readme: Path, folder: Path = FOLDER) -> bool:
    """Replace the block between :data:`README_MARKERS` in ``readme``; True when it changed."""
    text = readme.read_text()
    a, b = text.index(README_MARKERS[0]), text.index(README_MARKERS[1]) + len(README_MARKERS[1])
    new = text[:a] + readme_block(folder) + text[b:]
    if new != text:
        records.write_text(readme, new)
    return new != text


def load_study(table_dir: str | Path, only: str | None = None) -> list[dict]:
    """The runs of a table with their ``analysis`` rows (columns as arrays) and ``analysis_summary``.

    Parameters
    ----------
    table_dir : str or pathlib.Path
        A table's folder of run folders, each analysed (``scripts/analyze``).
    only : str, optional
        A regular expression: the runs whose folder name matches it (:func:`analysis.runs.folders`).

    Returns
    -------
    list of dict
        :func:`analysis.runs.load` of each run plus ``analysis`` (column -> (n_snapshots,) array),
        ``analysis_summary`` and ``folder``.

    Raises
    ------
    analysis.runs.RunError
        A run without ``analysis.csv`` (named, with the fix).
    """
    out = []
    for run in runs.load_table(table_dir, only):
        folder = Path(table_dir) / run["name"]
        if not (folder / "analysis.csv").is_file():
            raise runs.RunError(f"{folder}: analysis.csv is missing; run scripts/analyze {folder}")
        with open(folder / "analysis.csv", newline="") as f:
            rows = list(csv.DictReader(f))
        run["analysis"] = {k: np.array([_num(r[k]) for r in rows]) for k in rows[0]}
        run["analysis_summary"] = json.loads((folder / "analysis.json").read_text())
        run["folder"] = folder
        out.append(run)
    return out


def _num(v):
    try:
        return float(v)
    except ValueError:
        return v  # a text column (the snapshot's file name)


def label(run: dict) -> str:
    """Legend label: the run's description."""
    return run["name"]


#: Line styles of the runs within one (shape, stress) group, in turn (:func:`run_styles`).
LINE_STYLES = ("-", "--", ":", "-.", (0, (5, 1)), (0, (3, 1, 1, 1, 1, 1)))


def run_styles(study: list[dict]) -> list[dict]:
    """The colour and line style of each run, as matplotlib keywords, in the study's order.

    Parameters
    ----------
    study : list of dict
        Runs as :func:`analysis.runs.load` gives them (``summary`` with ``shape`` and
        ``confining_stress_pa``).

    Returns
    -------
    list of dict
        One ``{"color": ..., "linestyle": ...}`` per run. Each run takes its own colour
        (:func:`distinct_colours`) where the study is one (shape, stress) group or one run per group. Where
        several groups hold several runs each (seeds), the runs of a group share one colour and
        take :data:`LINE_STYLES` in turn, so that a figure of several shapes reads by shape. The
        legend still names every run.
    """
    keys = [(r["summary"].get("shape"), r["summary"].get("confining_stress_pa")) for r in study]
    groups = list(dict.fromkeys(keys))
    if len(groups) in (1, len(study)):
        return [{"color": c, "linestyle": "-"} for c in distinct_colours(len(study))]
    colours = distinct_colours(len(groups))
    seen: dict = {}
    out = []
    for key in keys:
        i = seen[key] = seen.get(key, -1) + 1
        out.append({"color": colours[groups.index(key)], "linestyle": LINE_STYLES[i % len(LINE_STYLES)]})
    return out


def distinct_colours(n: int) -> list:
    """``n`` colours that differ from each other: matplotlib's cycle (``C0``-``C9``) up to 10, the
    20 of ``tab20`` up to 20, and ``n`` evenly spaced samples of ``turbo`` beyond, so that no two
    runs or groups of one figure ever share a colour by the cycle wrapping.

    Returns
    -------
    list of length n
        Matplotlib colours (names or RGBA tuples).
    """
    if n <= 10:
        return [f"C{k}" for k in range(n)]
    if n <= 20:
        return [matplotlib.colormaps["tab20"](k) for k in range(n)]
    return [matplotlib.colormaps["turbo"](x) for x in np.linspace(0.0, 1.0, n)]


def shape_name(shape: str) -> str:
    """A shape as figures name it: a run's ``params.json`` shape without the template library's
    prefix (``seed2_rhombus`` -> ``rhombus``)."""
    return re.sub(r"^seed2_", "", shape)


#: How each angle of a cell is drawn: (label, marker, filled). The end window is drawn apart and
#: never as critical: a cell's critical angle is over the runs that met the criterion only.
ANGLES = {"peak": ("peak", "o", True), "critical": ("critical state", "s", True),
          "end": ("end window (criterion not met)", "s", False)}


def cell_errorbars(ax, x, cells: list[dict], which: str, color=None, offset: float = 0.0, label: str | None = None,
                   line: bool = False) -> list[dict]:
    """Draw one angle of study cells (:func:`analysis.headline.cells`) as mean +- its 95 % interval.

    Parameters
    ----------
    ax : matplotlib Axes
    x : (n,) array_like
        The abscissa of each cell.
    cells : list of dict
        ``n`` rows of :func:`analysis.headline.cells`.
    which : str
        ``peak``, ``critical`` or ``end`` (:data:`ANGLES`); for ``end`` only the cells where no run
        reached the critical state are drawn, so an end value never stands in for a critical one.
    color, offset
        Matplotlib colour; a shift of x (same unit) to keep overlapping bars apart.
    label, line
        The legend entry (default: the angle's, :data:`ANGLES`); join the points with a line.

    Returns
    -------
    list of dict
        The points drawn: ``x``, ``angle``, ``mean``, ``half_width`` (deg; NaN where a single
        run gives no interval, drawn without a bar) and ``runs``.
    """
    text, marker, filled = ANGLES[which]
    drawn = []
    for xi, c in zip(x, cells):
        if which == "end" and c["critical_runs"] > 0:
            continue
        m, h = c[f"{which}_mean"], c[f"{which}_half_width"]
        if not np.isfinite(m):
            continue
        n = c["critical_runs"] if which == "critical" else c["runs"]
        drawn.append({"x": float(xi) + offset, "angle": which, "mean": float(m),
                      "half_width": float(h) if np.isfinite(h) else float("nan"), "runs": int(n)})
    if drawn:
        xs, ms = [d["x"] for d in drawn], [d["mean"] for d in drawn]
        err = [0.0 if np.isnan(d["half_width"]) else d["half_width"] for d in drawn]
        ax.errorbar(xs, ms, yerr=err, fmt=marker + ("-" if line else ""), color=color, mfc=None if filled else "none",
                    capsize=3, lw=1, label=text if label is None else label)
    return drawn


def inputs_of(study: list[dict], extra=()) -> list[Path]:
    files = [r["folder"] / f for r in study for f in ("summary.json", "history.csv", "analysis.csv", "analysis.json")]
    return files + [Path(p) for p in extra]


def main(name: str, doc: str, build, argv=None, extra_inputs=(), snapshots: bool = False) -> int:
    """Parse ``TABLE_DIR --out DIR``, call ``build(study) -> (figure, rows)``, write the outputs.
    ``snapshots``: the figure reads the runs' snapshots, so every run folder must hold them (checked
    before any work: a collected copy under ``results/studies/*/runs`` has none). A bad input is
    named on stderr with its fix, exit status 2, nothing written."""
    ap = argparse.ArgumentParser(prog=f"python -m analysis.fig_{name}", description=doc.splitlines()[0])
    ap.add_argument("table_dir")
    ap.add_argument("--out", required=True)
    ap.add_argument("--only", default=None, metavar="REGEX", help="the runs whose folder name matches REGEX")
    a = ap.parse_args(argv)
    try:
        study = load_study(a.table_dir, a.only)
        for r in study if snapshots else ():
            snapshot.files(r["folder"])
        fig, rows = build(study)
    except (runs.RunError, snapshot.SnapshotError) as err:
        print(f"fig_{name}: {err}", file=sys.stderr)
        return 2
    out = Path(a.out)
    png = records.write_figure(out / f"fig_{name}.png", fig, f"analysis/fig_{name}.py")
    table = records.write_csv(out / f"fig_{name}.csv", rows)
    manifest_path = out / "manifest.json"
    manifest = json.loads(manifest_path.read_text()) if manifest_path.is_file() else {}
    manifest[png.name] = {"script": f"analysis/fig_{name}.py", "data": table.name,
                          "inputs": records.portable({str(records.collected_copy(p)): records.sha256(p)
                                                     for p in inputs_of(study, extra_inputs) if p.is_file()}),
                          "git": records.git_commit()}
    records.write_json(manifest_path, dict(sorted(manifest.items())))
    print(f"[fig_{name}] {png}", flush=True)
    return 0


def _registry_main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m analysis.figures", description="The registry of study figures.")
    g = ap.add_mutually_exclusive_group(required=True)
    g.add_argument("--names", metavar="SCENE", help="print the figures of SCENE's studies, one a line")
    g.add_argument("--names-for", metavar="TABLE_DIR", help="the same, for the scene that made TABLE_DIR's runs")
    g.add_argument("--readme", metavar="README", help="rewrite README's table of study figures")
    g.add_argument("--runs-of", metavar="TABLE_DIR", help="print TABLE_DIR's run folders (with --only: those matching), one a line")
    ap.add_argument("--only", default=None, metavar="REGEX",
                    help="with --runs-of or --names-for: the run folders whose name matches REGEX (a size of a series "
                         "whose other runs are still going)")
    a = ap.parse_args(argv)
    try:
        if a.runs_of:
            print("\n".join(str(p) for p in runs.folders(a.runs_of, a.only)))
            return 0
        if a.readme:
            print("changed" if write_readme_block(Path(a.readme)) else "unchanged", file=sys.stderr)
            return 0
        print("\n".join(figure_names(a.names or scene_of(a.names_for, a.only))))
    except (ValueError, runs.RunError) as err:
        print(f"analysis.figures: {err}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(_registry_main())
