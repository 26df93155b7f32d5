"""Shared fixtures. YADE tests fail (never skip) when YADE is missing: scripts/setup installs it."""
from __future__ import annotations

import json
from pathlib import Path

import pytest

from shapes.characterize2d import outline_files
from yade_cases import launcher

from shapes.records.paths import REPO  # noqa: E402
BUNDLED = REPO / "shapes" / "data" / "stoyan_sand" / "sand_outlines_long.csv"


@pytest.fixture(scope="session")
def bundled_grains():
    """The 49 bundled real outlines: list of (grain_id, group, (50, 2) array)."""
    return outline_files.read_outline_csv(BUNDLED)


def _yade_runner(folder: Path):
    """Run a YADE scene headless with one thread in ``folder``; returns the JSON it wrote to its first argument."""
    def run(script, *args, threads=1, timeout=300, env=None):
        try:
            launcher.yade_executable()
        except launcher.YadeMissing as err:
            pytest.fail(f"{err} -- YADE tests never skip")
        out = folder / f"{Path(script).stem}-{len(list(folder.iterdir()))}.json"
        res = launcher.run(REPO / script, [out, *args], threads=threads, timeout=timeout, cwd=folder, env=env)
        assert res.returncode == 0, f"YADE failed ({res.returncode}):\n{res.stdout[-3000:]}\n{res.stderr[-3000:]}"
        return json.loads(out.read_text())
    return run


@pytest.fixture
def run_yade(tmp_path):
    """Run a YADE scene headless with one thread; returns the JSON it wrote to its first argument."""
    return _yade_runner(tmp_path)


@pytest.fixture(scope="module")
def run_yade_once(tmp_path_factory):
    """:func:`run_yade` for a module-scoped fixture (one YADE run shared by a module's tests)."""
    return _yade_runner(tmp_path_factory.mktemp("yade"))
