"""Read the run folders of a study table (``$RUNS_ROOT/<scene>/<table>/<description>``) without YADE.

A run folder holds ``params.json`` (which also says what the run is: :func:`describe`),
``history.csv`` (with the generic columns ``x``, ``stress_ratio``, ``eps_v``), ``summary.json``
and ``provenance.json`` (written by :class:`yade_cases.runfolder.Run`); :func:`load` returns them
as one dict with the history as numpy columns.
"""
from __future__ import annotations

import csv
import json
import re
from pathlib import Path

import numpy as np

from analysis import strength


class RunError(ValueError):
    """A run folder that is missing a file or unfinished (names the folder and the fix)."""


def load(folder: str | Path) -> dict:
    """One run: ``name``, ``params``, ``summary``, ``provenance`` and ``history`` (column -> (n,) array).

    Parameters
    ----------
    folder : str or pathlib.Path
        A run folder (``params.json``, ``summary.json``, ``history.csv``; ``provenance.json`` optional).

    Returns
    -------
    dict
        ``name`` (the folder's name), ``folder`` (its path, as given), ``params``, ``summary``,
        ``provenance`` (dicts) and ``history`` (column -> (n,) array, SI units).

    Raises
    ------
    RunError
        A file is missing (named, with the fix).
    """
    folder = Path(folder)
    for name in ("params.json", "summary.json", "history.csv"):
        if not (folder / name).is_file():
            raise RunError(f"{folder}: {name} is missing; run (or resume) the table line that makes it")
    try:
        with open(folder / "history.csv", newline="") as f:
            rows = list(csv.DictReader(f))
        history = {k: np.array([float(r[k]) for r in rows]) for k in (rows[0] if rows else {})}
    except (ValueError, TypeError, csv.Error, UnicodeDecodeError) as err:
        raise RunError(f"{folder}: history.csv is unreadable ({err}); rerun the table line that makes it") from None
    prov = folder / "provenance.json"
    out = {"name": folder.name, "folder": str(folder), "history": history}
    for key, path in (("params", folder / "params.json"), ("summary", folder / "summary.json"), ("provenance", prov)):
        try:
            out[key] = json.loads(path.read_text()) if path.is_file() else {}
        except (ValueError, UnicodeDecodeError) as err:
            raise RunError(f"{path} is not JSON ({err}); rerun the table line that makes it") from None
    if not isinstance(out["summary"], dict) or "status" not in out["summary"]:
        raise RunError(f"{folder}: summary.json has no status; rerun the table line that makes it")
    return out


def folders(root: str | Path, only: str | None = None) -> list[Path]:
    """The run folders under ``root`` (one table: those with a ``params.json``), sorted by name;
    with ``only``, those whose name matches that regular expression (``re.search``)."""
    root = Path(root)
    found = sorted(p for p in root.iterdir() if (p / "params.json").is_file()
                   and (not only or re.search(only, p.name))) if root.is_dir() else []
    if not found:
        raise RunError(f"{root}: no run folders{f' matching {only!r}' if only else ''}; run the table first "
                       "(scripts/batch TABLE SCENE.py)")
    return found


def kind(run: dict) -> str:
    """The run's loading kind (``biaxial`` or ``shear``), as its ``params.json`` says."""
    try:
        return run["params"]["kind"]
    except KeyError:
        raise RunError(f"{run['name']}: params.json has no 'kind' (a run folder made before the scenes described "
                       "themselves); rerun its table line") from None


def criterion(run: dict) -> dict:
    """The critical-state criterion the run's summary was judged under (its ``critical_criterion``:
    the loading's, or the one of ``scripts/analyze --rejudge``), as keyword arguments of
    :func:`analysis.strength.critical_state`; the loading's (``params.json``) when the summary has none."""
    c = run["summary"].get("critical_criterion")
    if isinstance(c, dict) and {"span", "ratio_rate", "volume_rate"} <= set(c):
        return {k: float(c[k]) for k in ("span", "ratio_rate", "volume_rate")}
    return strength.criterion_of(run["params"], kind(run))


def cell(run: dict) -> tuple[str, float, int, float]:
    """The study cell a run belongs to: (shape, confining stress in Pa, particles, inertial
    number); the runs of one cell differ only in their seed. Particles 0 and inertial number -1
    where the run did not record them (never NaN: a NaN key would put each run in a cell of its own)."""
    d, p = describe(run), run["params"]
    return (d["shape"], float(d["confining_stress_pa"]), int(run["summary"].get("n_particles") or 0),
            float(p["inertial"]) if "inertial" in p else -1.0)


def describe(run: dict) -> dict:
    """What the run is, from its ``params.json``: scene, kind, confining stress (Pa), shape, seed."""
    p = run["params"]
    return {k: p[k] for k in ("scene", "kind", "confining_stress_pa", "shape", "seed")}


def load_table(root: str | Path, only: str | None = None) -> list[dict]:
    """Every run folder under ``root`` (one table; ``only``: :func:`folders`), sorted by name; the
    first faulty one raises."""
    return [load(p) for p in folders(root, only)]


def load_each(root: str | Path) -> tuple[list[dict], list[dict]]:
    """Every run folder under ``root`` that loads, and one ``{"item", "reason"}`` per folder that
    does not (each fails alone)."""
    good, bad = [], []
    for p in folders(root):
        try:
            good.append(load(p))
        except RunError as err:
            bad.append({"item": str(p), "reason": str(err)})
    return good, bad
