"""The repository's own code as a graph: which project modules a file imports (read with
:mod:`ast`, nothing is executed), and the closure of a command's code.

What a step of the workflow depends on is then computed, never listed by hand: the command's
script, the modules it runs (``-m shapes.clumps.cli``, also inside a ``scripts/`` shell script),
every project module they import, transitively, and the ``__init__.py`` of each package on the
way (importing ``a.b`` runs ``a/__init__.py``).
"""
from __future__ import annotations

import ast
import re
from functools import lru_cache
from pathlib import Path

from .paths import REPO

__all__ = ["PACKAGES", "module_name", "module_file", "imports_of", "closure", "command_code"]

#: The project's top-level packages, in import order (each may import only those before it).
PACKAGES = ("shapes", "analysis", "yade_cases", "studies")


def module_name(path: str | Path, root: Path = REPO) -> str:
    """Dotted module name of a ``.py`` file under ``root`` (``shapes/clumps/cli.py`` ->
    ``shapes.clumps.cli``; a package's ``__init__.py`` -> the package)."""
    parts = list(Path(path).resolve().relative_to(root).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def module_file(name: str, root: Path = REPO) -> Path | None:
    """The file of a project module or package (``None`` when it is not one of the project's)."""
    base = root.joinpath(*name.split("."))
    for cand in (base.with_suffix(".py"), base / "__init__.py"):
        if cand.is_file():
            return cand
    return None


@lru_cache(maxsize=None)
def _imports(path: Path, root: Path) -> tuple[str, ...]:
    tree = ast.parse(path.read_text(), filename=str(path))
    here = module_name(path, root).split(".")
    package = here if path.name == "__init__.py" else here[:-1]
    names = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names += [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = package[:len(package) - node.level + 1] if node.level else []
            mod = ".".join(base + ([node.module] if node.module else []))
            names.append(mod)
            names += [f"{mod}.{a.name}" for a in node.names if a.name != "*"]  # submodules imported by name
    return tuple(sorted(set(n for n in names if n)))


def imports_of(path: str | Path, root: Path = REPO, project_only: bool = True) -> list[str]:
    """Modules a file imports (anywhere in it, inside functions too), relative imports resolved.

    Parameters
    ----------
    path : str or pathlib.Path
        A Python file under ``root``.
    root : pathlib.Path
        The repository's root.
    project_only : bool
        Keep only the project's own modules (those :func:`module_file` finds); otherwise also
        third-party ones, and ``from pkg import name`` yields ``pkg.name`` whatever ``name`` is.

    Returns
    -------
    list of str
        Dotted names, sorted.
    """
    names = _imports(Path(path).resolve(), root)
    return [n for n in names if module_file(n, root)] if project_only else list(names)


def closure(files, root: Path = REPO) -> list[str]:
    """Every project file the given Python files import, transitively, with the packages'
    ``__init__.py`` on the way and the files themselves.

    Parameters
    ----------
    files : iterable of str or pathlib.Path
        Python files (absolute, or relative to ``root``).
    root : pathlib.Path
        The repository's root.

    Returns
    -------
    list of str
        Paths relative to ``root`` (POSIX), sorted.
    """
    todo = [root / f for f in files]
    seen: set[Path] = set()
    while todo:
        f = todo.pop().resolve()
        if f in seen or not f.is_file():
            continue
        seen.add(f)
        name = module_name(f, root).split(".")
        for k in range(1, len(name)):  # the enclosing packages run first
            if (init := module_file(".".join(name[:k]), root)) is not None:
                todo.append(init)
        todo += [module_file(n, root) for n in imports_of(f, root)]
    return sorted(p.relative_to(root).as_posix() for p in seen)


_MODULE = re.compile(r"-m\s+\"?([A-Za-z_][\w.$]*)")


def _modules_in_shell(text: str, root: Path) -> list[Path]:
    """The project modules a shell script runs with ``python -m NAME`` (a ``$var`` in the name
    matches any text: ``analysis.fig_$name`` -> every ``analysis/fig_*.py``)."""
    out = []
    for name in _MODULE.findall(text):
        if "$" in name:
            pattern = re.sub(r"\$\w+|\$\{\w+\}", "*", name).replace(".", "/") + ".py"
            out += sorted(root.glob(pattern))
        elif (f := module_file(name, root)) is not None:
            out.append(f)
    return out


def command_code(command: list[str], root: Path = REPO) -> list[str]:
    """The code a command of the project runs: its words that are project scripts (a ``scripts/``
    entry, which starts with ``#!``, or a scene's ``.py``), the shell scripts they source, the modules
    run with ``-m``, and the import closure of all of these. A word naming a data file (a table, an
    output such as ``results/REPORT.md``) is not code, even where its text names a module.

    Parameters
    ----------
    command : list of str
        The command's words (paths relative to ``root``, or absolute).
    root : pathlib.Path
        The repository's root.

    Returns
    -------
    list of str
        Paths relative to ``root`` (POSIX), sorted.
    """
    plain, python = set(), []
    words = list(command)
    for k, w in enumerate(words):
        if k and words[k - 1] == "-m" and (f := module_file(w, root)) is not None:
            python.append(f)
            continue
        p = Path(w) if Path(w).is_absolute() else root / w
        if not p.is_file() or not p.resolve().is_relative_to(root):
            continue
        if p.suffix == ".py":
            python.append(p)
            continue
        text = p.read_text(errors="replace")
        if not text.startswith("#!"):  # a data file the command reads or writes (a table, REPORT.md), not code
            continue
        plain.add(p.resolve().relative_to(root).as_posix())
        for src in re.findall(r"(?:source|\.)\s+\"?\$\(dirname [^)]*\)\"?/([\w.-]+)", text):
            if (p.parent / src).is_file():
                plain.add((p.parent / src).resolve().relative_to(root).as_posix())
        python += _modules_in_shell(text, root)
    return sorted(plain | set(closure(python, root)))
