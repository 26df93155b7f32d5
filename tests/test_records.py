"""Result files (shapes/records.py): modes follow the umask; a folder is one run's, swapped in whole."""
from __future__ import annotations

import os
import stat

import pytest

from conftest import REPO
from shapes import records


@pytest.mark.parametrize("mask, mode", [(0o022, 0o644), (0o002, 0o664), (0o077, 0o600)])
def test_outputs_follow_the_umask(tmp_path, mask, mode):
    old = os.umask(mask)
    try:
        f = records.write_text(tmp_path / "a.txt", "x")
        with records.swapped_folder(tmp_path / "out") as new:
            records.write_json(new / "b.json", {})
    finally:
        os.umask(old)
    assert stat.S_IMODE(f.stat().st_mode) == mode
    assert stat.S_IMODE((tmp_path / "out" / "b.json").stat().st_mode) == mode
    assert stat.S_IMODE((tmp_path / "out").stat().st_mode) == 0o777 & ~mask


def test_a_folder_is_replaced_whole_and_a_failed_run_leaves_it(tmp_path):
    out = tmp_path / "out"
    with records.swapped_folder(out, parameters={"n": 1}) as new:
        records.write_text(new / "old_only.txt", "1")
        records.write_text(new / "both.txt", "1")
    with records.swapped_folder(out) as new:
        records.write_text(new / "both.txt", "2")
    assert sorted(p.name for p in out.iterdir()) == ["both.txt", records.MANIFEST]  # no file of the first run
    with pytest.raises(RuntimeError, match="all failed"):
        with records.swapped_folder(out) as new:
            records.write_text(new / "both.txt", "3")
            raise RuntimeError("all failed")
    assert (out / "both.txt").read_text() == "2"
    assert [p.name for p in tmp_path.iterdir()] == ["out"]  # no fresh or old folder left beside it
    assert records.check_same_run(out, ["both.txt"])["files"] == {"both.txt": records.sha256(out / "both.txt")}


def test_parts_from_another_run_are_refused(tmp_path):
    out = tmp_path / "out"
    with records.swapped_folder(out) as new:
        records.write_text(new / "pca.json", "{}")
        records.write_text(new / "descriptors.csv", "a\n")
    records.write_text(out / "pca.json", '{"other": 1}')  # e.g. copied in from another run
    with pytest.raises(records.MixedOutputs, match=r"pca.json is not the file of the run recorded in .*manifest.json"):
        records.check_same_run(out, ["descriptors.csv", "pca.json"])
    with pytest.raises(records.MixedOutputs, match="scores.csv"):
        records.check_same_run(out, ["scores.csv"])


def test_out_that_is_a_file_or_a_folder_of_other_files_is_refused_before_work(tmp_path):
    f = tmp_path / "out"
    f.write_text("data")
    with pytest.raises(records.OutputFolderError, match="is a file; give a folder"):
        with records.swapped_folder(f):
            pytest.fail("the block ran")
    assert f.read_text() == "data"
    home = tmp_path / "home"  # e.g. --out . or --out ~: never wiped
    records.write_text(home / "thesis.tex", "years of work")
    records.write_text(home / "a.npz", "")
    with pytest.raises(records.OutputFolderError, match=r"holds thesis.tex, which this command did not make"):
        with records.swapped_folder(home, own=("*.npz",)):
            pytest.fail("the block ran")
    (home / "thesis.tex").unlink()
    records.check_out_folder(home, own=("*.npz",))  # a folder of such outputs made before manifests
    with records.swapped_folder(home, own=("*.npz",)) as new:
        records.write_text(new / "sub" / "b.npz", "")
    records.check_out_folder(home)  # now listed by its manifest, subfolder included
    records.write_text(home / "added.txt", "")
    with pytest.raises(records.OutputFolderError, match="holds added.txt"):
        records.check_out_folder(home)


def test_a_figure_names_its_paths_as_records_do_also_after_an_equals_sign(tmp_path):
    """``--out=/abs/repo/results/x`` is recorded as ``--out=results/x``, like ``--out /abs/...``."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from PIL import Image
    from shapes import records
    out = tmp_path / "f.png"
    records.write_figure(out, plt.figure(), f"scripts/x --out={records.REPO / 'results' / 'x'} --in {records.REPO / 'a.csv'}")
    assert Image.open(out).info["Software"] == "scripts/x --out=results/x --in a.csv"


def test_committed_figures_name_no_machine_path():
    """Every committed PNG's text chunks (the command that made it, :func:`shapes.records.write_figure`)
    name repository-relative paths: no absolute path and no home or run root of this machine. The
    pixel data is zlib-compressed, so byte runs such as '/k/W' inside it are not paths."""
    import struct
    import subprocess
    listed = subprocess.run(["git", "ls-files", "results/*.png"], capture_output=True, text=True, cwd=REPO,
                            check=True).stdout.split()
    assert len(listed) > 50
    bad = []
    for name in listed:
        b, i = (REPO / name).read_bytes(), 8
        while i < len(b):
            (n,), kind = struct.unpack(">I", b[i:i + 4]), b[i + 4:i + 8]
            if kind in (b"tEXt", b"iTXt", b"zTXt"):
                text = b[i + 8:i + 8 + n].decode("latin-1")
                if "\0/" in text or str(REPO) in text or " /" in text:
                    bad.append(f"{name}: {text[:120]}")
            i += 12 + n
    assert not bad, bad
