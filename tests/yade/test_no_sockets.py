"""Scenes listen on no port (issue 14, item 9): YADE's launcher, run as a program, opens a telnet
prompt and an XML-RPC server; yade_cases.headless runs the same launcher without them."""
import json
import os
import subprocess
import sys

import pytest

from conftest import REPO
from yade_cases import launcher

pytestmark = pytest.mark.yade
PROBE = REPO / "tests" / "yade" / "listening_sockets.py"


def listening(cmd, tmp_path, **env):
    out = tmp_path / f"ports-{len(list(tmp_path.iterdir()))}.json"
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=300, cwd=tmp_path,
                         env={**os.environ, "PYTHONPATH": str(REPO), "PROBE_OUT": str(out), **env})
    assert res.returncode == 0, res.stdout[-2000:] + res.stderr[-2000:]
    return json.loads(out.read_text())


def test_yade_launcher_as_a_program_listens_and_the_headless_run_does_not(tmp_path):
    plain = [sys.executable, launcher.yade_executable(), "-n", "-x", "-j1", str(PROBE)]
    ports = listening(plain, tmp_path)
    assert any(9000 <= p < 9100 for p in ports) and any(21000 <= p < 21100 for p in ports), ports  # the probe sees them
    assert listening(launcher.yade_command(PROBE), tmp_path) == []


def test_yade_batch_jobs_through_scripts_batch_listen_on_no_port(tmp_path):
    """scripts/batch gives yade-batch scripts/yade-headless as the job executable (yade-batch's own
    status page over HTTP stays: it has no option to turn it off)."""
    table = REPO / "yade_cases" / "tables" / "binary_collision.table"
    assert listening([str(REPO / "scripts" / "batch"), str(table), str(PROBE), "--lines", "3"], tmp_path,
                     RUNS_ROOT=str(tmp_path / "runs"), JOBS="1") == []


def test_the_headless_run_takes_the_nice_level_yade_batch_asks_for(tmp_path):
    """yade-batch passes --nice (10 by default); Debian's launcher parses it and never applies it."""
    probe = tmp_path / "nice_probe.py"
    probe.write_text("import os, sys\nopen(sys.argv[1], 'w').write(str(os.nice(0)))\n")
    out = tmp_path / "nice.txt"
    cmd = launcher.yade_command(probe)
    cmd.insert(cmd.index(str(probe)), "--nice=7")
    res = subprocess.run([*cmd, str(out)], capture_output=True, text=True, timeout=300, cwd=tmp_path,
                         env={**os.environ, "PYTHONPATH": str(REPO)})
    assert res.returncode == 0, res.stdout[-2000:] + res.stderr[-2000:]
    assert int(out.read_text()) == min(os.nice(0) + 7, 19)  # the kernel caps niceness at 19 (a suite run under nice)
