"""The table reader (yade_cases/table.py): cells are data, descriptions are safe names, lines are
counted physically as YADE_BATCH=TABLE:LINE counts them."""
from __future__ import annotations

import contextlib
import os
import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import given, settings, strategies as st

from shapes import records
from yade_cases import launcher, table

REPO = Path(__file__).resolve().parents[1]


def write(tmp_path, text, name="t.table"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_cells_are_literals_with_physical_line_numbers(tmp_path):
    t = write(tmp_path, "# a comment\ndescription n sigma3 templates flag shape\n\n"
                        "a 10 1e5 'spheres' True [1,2.5]   # trailing comment\n# another\nb = 2e5 'x.npz' None (3,)\n")
    assert table.runnable_lines(t) == [4, 6]
    assert table.read_line(t, 4) == {"description": "a", "n": 10, "sigma3": 1e5, "templates": "spheres",
                                     "flag": True, "shape": [1, 2.5]}
    # '=' repeats the previous run's value, as in yade-batch
    assert table.read_line(t, 6) == {"description": "b", "n": 10, "sigma3": 2e5, "templates": "x.npz",
                                     "flag": None, "shape": (3,)}
    assert [(r["line"], r["description"], r["n"]) for r in launcher.table_lines(t)] == [(4, "a", 10), (6, "b", 10)]
    # a description may be bare or quoted; a bare number is its text
    assert [table.read_line(write(tmp_path, f"description\n{d}\n", "d.table"), 2) for d in ("'s1'", "1e5")] == [
        {"description": "s1"}, {"description": "1e5"}]


def test_the_os_system_cell_is_refused_and_nothing_runs(tmp_path):
    marker = tmp_path / "ran"
    t = write(tmp_path, f"description sigma3\nevil __import__('os').system('touch\\x20{marker}')\n")
    with pytest.raises(table.TableError, match=r"line 2, column 'sigma3'.*not a literal.*never run as Python"):
        table.read_line(t, 2)
    assert not marker.exists()


@pytest.mark.parametrize("desc", ["../../x", ".", ".hidden", "a/b", "..", "'../x'", "'a:b'", "''", "x\\y", "'~'", "[1]"])
def test_unsafe_descriptions_are_refused(tmp_path, desc):
    t = write(tmp_path, f"description n\n{desc} 1\n")
    with pytest.raises(table.TableError, match=r"line 2, column 'description'.*not a safe run-folder name"):
        table.read_line(t, 2)


@pytest.mark.parametrize("text, line, message", [
    ("description n m\na 1\n", 2, r"line 2: row is one cell short \(2 cells for the 3 columns description n m\)"),
    ("description n\na 1 2 3\n", 2, r"line 2: row is 2 cells too many"),
    ("description n\na spheres\n", 2, r"column 'n': 'spheres' is not a literal.*quoted string \('spheres'\)"),
    ("description n\na 1+1j\n", 2, r"column 'n': '1\+1j' is a complex"),
    ("description n\na {1:2}\n", 2, r"column 'n': .* is a dict"),
    ("description n\na =\n", 2, r"'=' repeats the previous run's value, but this is the first run"),
    ("description n\na 1\n=  2\n", 3, r"column 'description': '=' would repeat the previous run's description"),
    ("# only\n\n", 1, r"no header line"),
    ("n sigma3\n1 2\n", 2, r"no 'description' column"),
    ("description n n\na 1 2\n", 2, r"column\(s\) n named twice"),
    ("description !OMP_NUM_THREADS\na 1\n", 2, r"column '!OMP_NUM_THREADS' is not a parameter name"),
    ("# c\ndescription n\na 1\n", 2, r"line 2 is not a run \(it is the header\); the runs are on lines 3"),
    ("description n\na 1\n", 9, r"line 9 is not a run \(it is blank, a comment or past the end\)"),
])
def test_faults_name_the_table_line_column_and_fix(tmp_path, text, line, message):
    t = write(tmp_path, text)
    with pytest.raises(table.TableError, match=message) as e:
        table.read_line(t, line)
    assert str(t) in str(e.value)


@pytest.mark.parametrize("value, want", [("t.table:3", ("t.table", 3)), ("a:b/t.table:12", ("a:b/t.table", 12))])
def test_yade_batch_gives_the_table_and_line(value, want):
    path, line = table.batch_line(value)
    assert (str(path), line) == want


@pytest.mark.parametrize("value", ["t.table", "t.table:", ":3", "t.table:0", "t.table:x", "t.table:-1"])
def test_a_malformed_yade_batch_is_refused(value):
    with pytest.raises(table.TableError, match="is not TABLE:LINE"):
        table.batch_line(value)


def test_duplicate_descriptions_are_refused_for_the_whole_table(tmp_path):
    t = write(tmp_path, "description n\na 1\nb 2\na 3\n")
    with pytest.raises(table.TableError, match=r"line 4: description 'a' is already on line 2"):
        table.read_all(t)


def test_sbatch_array_gives_the_physical_lines_of_every_study_table(tmp_path):
    t = write(tmp_path, "# head comment\ndescription n\na 1\nb 2\nc 3\n\n# gap\nd 4\n")
    assert table.sbatch_command(t, "yade_cases/biaxial.py") == [
        "sbatch", "--array=3-5,8", "scripts/slurm-array", str(t), "yade_cases/biaxial.py"]
    # seed2_quick: three comment lines, the header on line 4, the eight shapes on lines 5-12
    out = subprocess.run([sys.executable, "-m", "yade_cases.table", "yade_cases/tables/seed2_quick.table",
                          "yade_cases/biaxial.py"], cwd=REPO, capture_output=True, text=True, check=True).stdout
    assert out == "sbatch --array=5-12 scripts/slurm-array yade_cases/tables/seed2_quick.table yade_cases/biaxial.py\n"


def test_sbatch_array_refuses_a_faulty_table_before_printing(tmp_path):
    t = write(tmp_path, "description n\nok 1\n../../x 2\n")
    res = subprocess.run([sys.executable, "-m", "yade_cases.table", str(t), "yade_cases/biaxial.py"], cwd=REPO,
                         capture_output=True, text=True)
    assert res.returncode == 2 and res.stdout == ""
    assert "line 3, column 'description'" in res.stderr


# ---- properties ---------------------------------------------------------------------------------

_names = st.from_regex(r"[a-z][a-z0-9_]{0,8}", fullmatch=True)
_numbers = st.one_of(st.integers(-10**12, 10**12), st.floats(allow_nan=False, allow_infinity=False))
_strings = st.from_regex(r"[A-Za-z0-9_./-]{0,12}", fullmatch=True)
_atoms = st.one_of(_numbers, _strings, st.booleans(), st.none())
_values = st.one_of(_atoms, st.lists(_atoms, max_size=4), st.tuples(_atoms, _atoms))


@settings(max_examples=60, deadline=None)
@given(columns=st.lists(_names, min_size=1, max_size=5, unique=True).filter(lambda c: "description" not in c),
       rows=st.lists(st.tuples(st.from_regex(r"[A-Za-z0-9_+=-]{1,10}", fullmatch=True).filter(lambda d: d != "="),
                               st.data()), min_size=1,
                     max_size=4, unique_by=lambda r: r[0]),
       comments=st.lists(st.sampled_from(["", "# note", "   ", "#"]), max_size=3))
def test_any_literal_table_reads_back_what_was_written(tmp_path_factory, columns, rows, comments):
    """A table of repr()-written literals reads back the same values, on the physical lines written."""
    head = ["description", *columns]
    text, expected, k = list(comments), {}, len(comments) + 1
    text.append(" ".join(head))
    for desc, data in rows:
        vals = [data.draw(_values) for _ in columns]
        cells = [desc] + [repr(v).replace(" ", "") for v in vals]
        text.append("  ".join(cells) + "   # run")
        k = len(text)
        expected[k] = dict(zip(head, [desc, *vals]))
    t = tmp_path_factory.mktemp("t") / "p.table"
    t.write_text("\n".join(text) + "\n")
    assert table.runnable_lines(t) == list(expected)
    for line, want in expected.items():
        assert table.read_line(t, line) == want


@settings(max_examples=200, deadline=None)
@given(cell=st.text(alphabet=st.characters(blacklist_categories=("Zs", "Cc", "Cs")), min_size=1, max_size=30)
       .filter(lambda c: "#" not in c and not any(ch.isspace() for ch in c)))
def test_any_cell_is_a_plain_literal_or_a_table_error(tmp_path_factory, cell):
    """Whatever is written in a cell, the reader returns plain data or raises TableError: never
    another exception, never an object that was evaluated."""
    t = tmp_path_factory.mktemp("c") / "c.table"
    t.write_text(f"description x\nrun {cell}\n")
    try:
        got = table.read_line(t, 2)["x"]
    except table.TableError:
        return
    assert table._plain(got)


@settings(max_examples=200, deadline=None)
@given(desc=st.text(alphabet=st.characters(blacklist_categories=("Cs",)), min_size=1, max_size=20).filter(lambda c: "#" not in c and not any(ch.isspace() for ch in c)))
def test_an_accepted_description_never_leaves_its_folder(tmp_path_factory, desc):
    t = tmp_path_factory.mktemp("d") / "d.table"
    t.write_text(f"description x\n{desc} 1\n", encoding="utf-8")
    try:
        got = table.read_line(t, 2)["description"]
    except table.TableError:
        return
    root = Path("/runs/table")
    assert (root / got).resolve().parent == root and got not in (".", "..")


def test_batch_and_slurm_array_refuse_a_hostile_table_before_any_job(tmp_path):
    """The os.system cell and the ../../ description stop scripts/batch (yade-batch) and
    scripts/slurm-array before YADE starts: nothing runs, nothing is written."""
    marker = tmp_path / "ran"
    t = write(tmp_path, f"description sigma3\nok 1e5\nevil __import__('os').system('touch\\x20{marker}')\n../../x 2e5\n")
    env = {**os.environ, "RUNS_ROOT": str(tmp_path / "runs")}
    res = subprocess.run([str(REPO / "scripts" / "batch"), str(t), "yade_cases/biaxial.py"], cwd=tmp_path, env=env,
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 2 and "line 3, column 'sigma3'" in res.stderr
    for line, column in (("3", "sigma3"), ("4", "description")):
        res = subprocess.run([str(REPO / "scripts" / "slurm-array"), str(t), str(REPO / "yade_cases" / "biaxial.py")],
                             cwd=tmp_path, env={**env, "SLURM_ARRAY_TASK_ID": line}, capture_output=True, text=True,
                             timeout=120)
        assert res.returncode == 2 and f"line {line}, column '{column}'" in res.stderr
    assert not marker.exists() and not (tmp_path / "runs").exists()


def test_line_lists_read_as_yade_batch_reads_them_and_back():
    assert table.parse_ranges("2,3-5,8,11-13") == [2, 3, 4, 5, 8, 11, 12, 13]
    assert table.line_ranges(table.parse_ranges("2,3-5,8,11-13")) == "2-5,8,11-13"
    for bad in ("3-", "a", "3,,4", "-2"):
        with pytest.raises(table.TableError, match="write it as 2,3-5,8"):
            table.parse_ranges(bad)


def test_a_batch_keeps_the_earlier_logs_of_the_lines_it_runs_and_leaves_the_others(tmp_path):
    """yade-batch writes each job's log afresh: before a batch, the logs of the lines it runs go
    to the end of <description>.earlier.log, segment after segment; another line's log (a batch
    of its own may be writing it) is not touched."""
    t = write(tmp_path, "# two runs\ndescription sigma3\na 1e5\nb 2e5\n")  # runs on physical lines 3 and 4
    logs = tmp_path / "logs"
    logs.mkdir()
    for segment in ("first\n", "second\n"):
        (logs / "a.log").write_text(f"a {segment}")
        (logs / "b.log").write_text(f"b {segment}")
        assert table.keep_logs(t, logs, [3]) == [logs / "a.earlier.log"]
    assert (logs / "a.earlier.log").read_text() == "a first\na second\n" and not (logs / "a.log").exists()
    assert (logs / "b.log").read_text() == "b second\n" and not (logs / "b.earlier.log").exists()
    assert table.keep_logs(t, logs) == [logs / "b.earlier.log"]  # every line; a's log is already moved
    assert table.keep_logs(t, tmp_path / "none") == []  # no log folder yet: nothing to keep


@contextlib.contextmanager
def running(folder):
    """Another process holding the run folder's lock, as a run does while it runs."""
    folder.mkdir(parents=True, exist_ok=True)
    code = ("import fcntl, sys, time; f = open(sys.argv[1], 'w'); fcntl.flock(f, fcntl.LOCK_EX); "
            "print('held', flush=True); time.sleep(300)")
    holder = subprocess.Popen([sys.executable, "-c", code, str(folder / records.RUN_LOCK)], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline() == "held\n"
        yield
    finally:
        holder.kill()
        holder.wait()


def test_a_run_folder_is_in_use_while_another_process_holds_its_lock(tmp_path):
    run = tmp_path / "a"
    assert not records.in_use(run)  # never run: no folder
    with running(run):
        assert records.in_use(run) and records.in_use(run)  # the probe takes nothing away
    assert not records.in_use(run) and (run / records.RUN_LOCK).is_file()  # the holder ended: free
    (run / records.RUN_LOCK).unlink()  # a folder without the lock file
    assert not records.in_use(run) and not (run / records.RUN_LOCK).exists()  # the probe never creates it


def test_a_batch_leaves_out_a_line_another_process_runs_and_its_live_log(tmp_path):
    """Line 3's run folder is held by another process (a batch of its own runs it): the plan leaves
    it out and does not touch the log that process writes; line 4 runs, its earlier log kept."""
    t = write(tmp_path, "# two runs\ndescription sigma3\na 1e5\nb 2e5\n")
    root = tmp_path / "runs"
    logs = records.table_logs(t, "biaxial", root)
    logs.mkdir(parents=True)
    for run in "ab":
        (logs / f"{run}.log").write_text(f"{run} live\n")
    a = records.table_runs(t, "biaxial", root) / "a"
    with running(a):
        assert table.batch_plan(t, "yade_cases/biaxial.py", None, root) == (logs, [4], {3: a})
        assert table.batch_plan(t, "biaxial", [3], root) == (logs, [], {3: a})
    assert (logs / "a.log").read_text() == "a live\n" and not (logs / "a.earlier.log").exists()
    assert (logs / "b.earlier.log").read_text() == "b live\n" and not (logs / "b.log").exists()
    assert table.batch_plan(t, "biaxial", [3], root) == (logs, [3], {})  # free again: it runs
    assert table.batch_plan(t, "biaxial", [4, 3, 4], root)[1] == [4, 3]  # once each, in the order asked (a
    # chunk asks for its begun lines first; yade-batch starts its jobs in this order)
    assert table.line_ranges([37, 38, 12]) == "37-38,12" and table.parse_ranges("37-38,12") == [37, 38, 12]
    with pytest.raises(table.TableError, match=r"lines \[2\] are not runs of it \(its runs are lines 3-4\)"):
        table.batch_plan(t, "biaxial", [2, 3], root)


def test_batch_refuses_when_every_line_asked_is_running_elsewhere(tmp_path):
    """scripts/batch on a line another process runs: exit 5 naming it, before yade-batch starts;
    that process's log is left as it is."""
    t = write(tmp_path, "description sigma3\nok 1e5\n")
    env = {**os.environ, "RUNS_ROOT": str(tmp_path / "runs")}
    log = records.table_logs(t, "biaxial", tmp_path / "runs") / "ok.log"
    log.parent.mkdir(parents=True)
    log.write_text("step 1\n")
    with running(records.table_runs(t, "biaxial", tmp_path / "runs") / "ok"):
        res = subprocess.run([str(REPO / "scripts" / "batch"), str(t), "yade_cases/biaxial.py", "--lines", "2"],
                             cwd=tmp_path, env=env, capture_output=True, text=True, timeout=120)
    assert res.returncode == table.BUSY == 5, res.stderr
    assert "line 2:" in res.stderr and "being run by another process" in res.stderr and "yade-batch" not in res.stdout
    assert log.read_text() == "step 1\n" and not log.with_name("ok.earlier.log").exists()
