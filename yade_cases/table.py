"""Parameter tables (yade-batch's format) read as data: cells are literals, never evaluated.

A table is whitespace-separated columns; its first non-blank, non-comment line is the header
(column names), every later non-blank line is one run. ``#`` starts a comment to the end of the
line, a cell ``=`` repeats the previous run's value, and lines are numbered physically (from 1,
comments and blank lines counted), exactly as ``YADE_BATCH=TABLE:LINE``, ``yade-batch --lines`` and
``scripts/slurm-array`` count them. This module is plain Python: it never imports YADE.

A cell is parsed with :func:`ast.literal_eval` (numbers, quoted strings, lists and tuples of them,
``True``/``False``/``None``); anything else (a name, a call, an operator) is refused. The
``description`` column names the run folder, so it must be a safe name: letters, digits and
``_.+-=``, no path separator, no ``..`` and no leading ``.``; it may be written bare (``tiny``) or quoted.

Command line (what ``scripts/sbatch-array`` runs)::

    python -m yade_cases.table TABLE SCRIPT      # prints the sbatch command for every run of TABLE
    python -m yade_cases.table --check TABLE     # checks every line; exit 2 naming the first fault
    python -m yade_cases.table --check TABLE --batch SCENE [--lines 3-5,8]
        # ... and before scripts/batch runs those lines (default all) in SCENE (:func:`batch_plan`):
        # prints the log folder, then the lines to run; a line whose run folder another process is
        # running is left out (exit 5 when none is left); each other one's log goes to the end of
        # <description>.earlier.log (yade-batch's --log overwrites a log: a resumed or re-collected
        # run once lost its earlier segments' output)
"""
from __future__ import annotations

import argparse
import ast
import re
import sys
from pathlib import Path

from shapes import records

DESCRIPTION = "description"
_SAFE_NAME = re.compile(r"[A-Za-z0-9_.+=-]+")
_COMMENT = re.compile(r"\s*#.*")


#: Exit status of a run refused because another process runs its folder (yade_cases/runfolder.py
#: ``EXIT["locked"]``), and of ``--check --batch`` when every line asked is being run so.
BUSY = 5


class TableError(ValueError):
    """A table that cannot be run as written: the message names the table, the line, the column
    and the fix."""


def _lines(path: Path) -> list[tuple[int, list[str]]]:
    """(physical line number, cells) of every line with something left once comments are cut."""
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as e:
        raise TableError(f"table {path}: cannot be read ({e}); give the path of a text table") from e
    out = []
    for k, raw in enumerate(text.split("\n"), start=1):  # read_text made \r\n and \r into \n, as YADE's readlines
        cells = _COMMENT.sub("", raw).split()
        if cells:
            out.append((k, cells))
    return out


def _header(path: Path, lines) -> list[str]:
    if not lines:
        raise TableError(f"table {path}: no header line; the first non-comment line names the columns "
                         f"(e.g. 'description n sigma3')")
    k, head = lines[0]
    where = f"table {path}, line {k} (the header)"
    for name in head:
        if not name.isidentifier():
            raise TableError(f"{where}: column {name!r} is not a parameter name; use letters, digits and _ "
                             f"(yade-batch's '!' columns are not supported)")
    dup = sorted({h for h in head if head.count(h) > 1})
    if dup:
        raise TableError(f"{where}: column(s) {', '.join(dup)} named twice; give each column once")
    if DESCRIPTION not in head:
        raise TableError(f"{where}: no '{DESCRIPTION}' column; add one, it names each run's folder")
    return head


def parse_cell(text: str, column: str, where: str):
    """One cell's value: a Python literal (``ast.literal_eval``), or, in the ``description``
    column only, a bare safe name.

    Parameters
    ----------
    text : str
        The cell as written (no whitespace inside).
    column : str
        Its column's name.
    where : str
        "table T, line L" for the messages.

    Raises
    ------
    TableError
        When the cell is not a literal, or the description is not a safe name.
    """
    try:
        value = ast.literal_eval(text)
    except (ValueError, TypeError, SyntaxError, MemoryError, RecursionError):
        if column != DESCRIPTION:
            raise TableError(f"{where}, column {column!r}: {text!r} is not a literal; write a number, a quoted "
                             f"string ('{text}') or a list; cells are data, never run as Python") from None
        value = text
    if column == DESCRIPTION:
        return safe_name(value if isinstance(value, str) else text, where)
    if not _plain(value):
        raise TableError(f"{where}, column {column!r}: {text!r} is a {type(value).__name__}; write a number, a quoted "
                         f"string, True/False/None or a list or tuple of them")
    return value


def _plain(value) -> bool:
    if value is None or isinstance(value, (bool, int, float, str)):
        return True
    return isinstance(value, (list, tuple)) and all(_plain(v) for v in value)


def safe_name(value, where: str) -> str:
    """``value`` if it is a safe folder name (letters, digits, ``_.+-=``; no ``..``, not starting
    with ``.``: ``.`` is the runs folder itself and hidden names are the writers' temporary folders),
    else TableError."""
    if (not isinstance(value, str) or not _SAFE_NAME.fullmatch(value) or ".." in value
            or value.startswith(".")):
        raise TableError(f"{where}, column {DESCRIPTION!r}: {value!r} is not a safe run-folder name; use letters, "
                         f"digits and _.+-= only, not starting with '.', without '..' or a path separator")
    return value


def batch_line(value: str) -> tuple[Path, int]:
    """The table and physical line of ``YADE_BATCH=TABLE:LINE`` (as yade-batch and
    ``scripts/slurm-array`` set it); TableError naming the fix when it is not of that form."""
    path, sep, line = value.rpartition(":")
    if not sep or not path or not line.isdigit() or int(line) < 1:
        raise TableError(f"YADE_BATCH={value!r} is not TABLE:LINE (a table path and a physical line number from 1); "
                         f"e.g. YADE_BATCH=yade_cases/tables/biaxial_tiny.table:3")
    return Path(path), int(line)


def runnable_lines(path: str | Path) -> list[int]:
    """Physical line numbers (from 1, comments and blank lines counted) of the table's runs: what
    ``YADE_BATCH=TABLE:LINE`` and ``sbatch --array`` take."""
    path = Path(path)
    lines = _lines(path)
    _header(path, lines)
    return [k for k, _ in lines[1:]]


def read_line(path: str | Path, line: int) -> dict:
    """The parameters of one run: the header's columns mapped to the values of physical line ``line``.

    Parameters
    ----------
    path : str or Path
        The table.
    line : int
        Physical line number, from 1 (comments and blank lines counted, as ``YADE_BATCH=TABLE:LINE``).

    Returns
    -------
    dict
        Column name -> value (int, float, str, bool, None, list or tuple); ``description`` a safe name.

    Raises
    ------
    TableError
        Naming the table, the line, the column and the fix, before anything runs.
    """
    path = Path(path)
    lines = _lines(path)
    head = _header(path, lines)
    runs = dict(lines[1:])
    if line not in runs:
        raise TableError(f"table {path}: line {line} is not a run (it is "
                         f"{'the header' if line == lines[0][0] else 'blank, a comment or past the end'}); "
                         f"the runs are on lines {line_ranges(list(runs)) or '(none)'}")
    order = list(runs)
    return _values(path, head, runs, order, order.index(line))


def _values(path: Path, head: list[str], runs: dict, order: list[int], i: int) -> dict:
    k = order[i]
    cells, where = runs[k], f"table {path}, line {k}"
    if len(cells) != len(head):
        n = len(head) - len(cells)
        short = f"{'one cell' if abs(n) == 1 else f'{abs(n)} cells'} {'short' if n > 0 else 'too many'}"
        raise TableError(f"{where}: row is {short} ({len(cells)} cells for the {len(head)} columns "
                         f"{' '.join(head)}); give one value per column")
    previous = None
    out = {}
    for col, text in zip(head, cells):
        if text == "=":
            if col == DESCRIPTION:
                raise TableError(f"{where}, column {col!r}: '=' would repeat the previous run's description, and two "
                                 f"runs would share one folder; give each run its own description")
            if i == 0:
                raise TableError(f"{where}, column {col!r}: '=' repeats the previous run's value, but this is the "
                                 f"first run; write the value")
            previous = previous or _values(path, head, runs, order, i - 1)
            out[col] = previous[col]
        else:
            out[col] = parse_cell(text, col, where)
    return out


def read_all(path: str | Path) -> list[dict]:
    """Every run of the table (as :func:`read_line`), each with its physical ``line``; the first
    faulty line raises :class:`TableError`. Descriptions must differ (each names a run folder)."""
    rows = [read_line(path, k) | {"line": k} for k in runnable_lines(path)]
    seen = {}
    for r in rows:
        if r[DESCRIPTION] in seen:
            raise TableError(f"table {path}, line {r['line']}: description {r[DESCRIPTION]!r} is already on line "
                             f"{seen[r[DESCRIPTION]]}; two runs would share one folder, give each its own")
        seen[r[DESCRIPTION]] = r["line"]
    return rows


def line_ranges(numbers: list[int]) -> str:
    """``[3, 4, 5, 7]`` -> ``"3-5,7"`` (SLURM's ``--array`` syntax), in the order given:
    ``[37, 38, 12]`` -> ``"37-38,12"`` (yade-batch's ``--lines`` keeps that order)."""
    out, start = [], None
    for i, n in enumerate(numbers):
        if start is None:
            start = n
        if i + 1 == len(numbers) or numbers[i + 1] != n + 1:
            out.append(str(start) if start == n else f"{start}-{n}")
            start = None
    return ",".join(out)


def parse_ranges(spec: str) -> list[int]:
    """``"3-5,7"`` -> ``[3, 4, 5, 7]`` (yade-batch's ``--lines`` and SLURM's ``--array`` syntax; the
    inverse of :func:`line_ranges`); TableError naming the spec when it is not of that form."""
    out = []
    for part in spec.split(","):
        first, dash, last = part.partition("-")
        if not first.isdigit() or (dash and not last.isdigit()):
            raise TableError(f"line list {spec!r}: {part!r} is not N or N-M; write it as 2,3-5,8")
        out += range(int(first), int(last or first) + 1)
    return out


def keep_logs(path: str | Path, logs: str | Path, lines=None) -> list[Path]:
    """Before a batch runs the table's physical ``lines`` (default all of its runs), move each one's
    log ``logs/<description>.log`` to the end of ``logs/<description>.earlier.log``: yade-batch
    writes a job's log afresh, so a run resumed (or a finished run collected again) would overwrite
    the output of its earlier segments. Lines not run by this batch are left alone (a batch of other
    lines of the same table may be writing theirs). Returns the earlier logs appended to."""
    logs = Path(logs)
    rows = {r["line"]: r[DESCRIPTION] for r in read_all(path)}
    out = []
    for k in sorted(rows) if lines is None else lines:
        log = logs / f"{rows.get(k)}.log"
        if k not in rows or not log.is_file():  # not a run (yade-batch skips it), or no log yet
            continue
        earlier = logs / f"{rows[k]}.earlier.log"
        with open(earlier, "ab") as f:
            f.write(log.read_bytes())
        log.unlink()
        out.append(earlier)
    return out


def _asked(path, every: list[int], lines=None) -> list[int]:
    """The physical ``lines`` asked of a table whose runs are on lines ``every`` (ascending), once
    each in the order asked (yade-batch starts its jobs in that order); all of ``every`` when
    ``lines`` is None. A line that is not a run is refused."""
    if lines is not None and (unknown := sorted(set(lines) - set(every))):
        raise TableError(f"table {path}: lines {unknown} are not runs of it (its runs are lines {line_ranges(every)}); "
                         "give the physical line numbers of its runs")
    return list(every) if lines is None else list(dict.fromkeys(lines))


def batch_plan(path: str | Path, scene: str | Path, lines=None, root: str | Path | None = None):
    """What ``scripts/batch`` runs of the table in ``scene`` (its file or name), before it starts:
    the physical ``lines`` asked (default every run), less those whose run folder another process
    is running now (:func:`shapes.records.in_use`: its job would be refused, and yade-batch's log
    would truncate the log that process is writing); the logs of the lines left go to their
    ``.earlier.log`` (:func:`keep_logs`).

    Returns
    -------
    logs : pathlib.Path
        The log folder (:func:`shapes.records.table_logs`).
    todo : list of int
        The lines to run, in the order asked (ascending when all are), which is the order
        yade-batch starts them in: a chunk asks for its begun lines first.
    busy : dict
        The lines left out, ``{line: run folder}``.
    """
    rows = {r["line"]: r[DESCRIPTION] for r in read_all(path)}
    asked = _asked(path, sorted(rows), lines)
    runs, logs = records.table_runs(path, scene, root), records.table_logs(path, scene, root)
    busy = {k: runs / rows[k] for k in asked if records.in_use(runs / rows[k])}
    todo = [k for k in asked if k not in busy]
    keep_logs(path, logs, todo)
    return logs, todo, busy


def sbatch_command(path: str | Path, script: str | Path, lines=None) -> list[str]:
    """The ``sbatch`` command that runs every line of the table (or only its physical ``lines``) as
    one array task each (after checking every line)."""
    lines = sorted(_asked(path, [r["line"] for r in read_all(path)], lines))
    if not lines:
        raise TableError(f"table {path}: no runs below the header; add a line per run")
    return ["sbatch", f"--array={line_ranges(lines)}", "scripts/slurm-array", str(path), str(script)]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="scripts/sbatch-array",
                                 description="Print the sbatch command that runs every line of a table as a SLURM "
                                             "array task (its physical line numbers), after checking every line.")
    ap.add_argument("--check", action="store_true", help="only check the table (and LINE when given); print nothing")
    ap.add_argument("table")
    ap.add_argument("script", nargs="?", help="the scene, e.g. yade_cases/biaxial.py")
    ap.add_argument("--line", type=int, help="with --check: check this line only")
    ap.add_argument("--batch", metavar="SCENE", help="with --check: before scripts/batch runs the table in SCENE, "
                    "print its log folder and the lines to run (those another process runs left out), and move "
                    "their logs to the end of <description>.earlier.log")
    ap.add_argument("--lines", help="with --batch: the lines asked (yade-batch's --lines; default all)")
    a = ap.parse_args(argv)
    try:
        if a.check:
            read_line(a.table, a.line) if a.line is not None else read_all(a.table)
            if a.batch:
                logs, todo, busy = batch_plan(a.table, a.batch, parse_ranges(a.lines) if a.lines else None)
                for k, run in busy.items():
                    print(f"warning: table {a.table} line {k}: {run} is being run by another "
                          "process (its lock is held); left out of this batch, its log left alone", file=sys.stderr)
                if not todo:
                    print(f"error: table {a.table}: every line asked is being run by another process; wait for "
                          "it, or ask for other lines", file=sys.stderr)
                    return BUSY
                print(f"{logs}\n{line_ranges(todo)}")
            return 0
        if a.script is None:
            ap.error("give the scene script (e.g. yade_cases/biaxial.py)")
        if not Path(a.script).is_file():
            raise TableError(f"scene {a.script}: no such file; give the scene script, e.g. yade_cases/biaxial.py")
        print(" ".join(sbatch_command(a.table, a.script)))
    except TableError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
