"""Tiny drained biaxial tests in a periodic cell (yade_cases/periodic_biaxial.py) on the lines of
yade_cases/tables/biaxial_tiny.table: 150 discs (and 150 spheres in 3D), 2 % axial strain.

YADE's PeriTriaxController holds sigma_3 within 1 % and the cell's axial length follows the true
strain rate asked exactly, the 2D depth stays put, the history's stresses are YADE's cell stress
and equal the Love-Weber sum of an exported snapshot with branches to the touching images, bad
parameters are refused before any work, the stop at the critical state works, and a run repeats
to the bit at -j1.
"""
import csv
import json
import math
import os
import shutil
import signal
import subprocess

import numpy as np
import pytest

from analysis import snapshot, stress
from shapes import records
from conftest import REPO
from yade_cases import launcher

pytestmark = pytest.mark.yade
TABLE = REPO / "yade_cases" / "tables" / "biaxial_tiny.table"
LINES = {name: k + 1 for k, line in enumerate(TABLE.read_text().splitlines())
         for name in [line.split()[0] if line and not line.startswith("#") else None] if name}
SCENE = REPO / "yade_cases" / "periodic_biaxial.py"


def periodic(runs, samples, name=None, table=TABLE, line=None):
    env = {"RUNS_ROOT": str(runs), "SAMPLES_ROOT": str(samples), "YADE_BATCH": f"{table}:{line or LINES[name]}"}
    res = launcher.run(SCENE, threads=1, timeout=900, cwd=runs, env=env)
    return res, records.table_runs(table, "periodic_biaxial", runs) / (name or "case")


def rows(run):
    with open(run / "history.csv") as f:
        return [{k: float(v) for k, v in r.items()} for r in csv.DictReader(f)]


@pytest.fixture(scope="module")
def discs(tmp_path_factory):
    runs = tmp_path_factory.mktemp("runs")
    res, run = periodic(runs, tmp_path_factory.mktemp("samples"), "tiny")
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]
    return run


def test_the_cell_holds_sigma3_and_loads_at_the_strain_rate_asked(discs):
    s = json.loads((discs / "summary.json").read_text())
    assert s["status"] == "done" and s["sample_cache"] == "miss"
    assert (s["scene"], s["kind"], s["confining_stress_pa"], s["shape"], s["seed"]) == \
        ("periodic_biaxial", "biaxial", 100e3, "spheres", 1)
    assert json.loads((discs / "params.json").read_text())["scene"] == "periodic_biaxial"
    assert s["servo_max_error"] < 0.01  # after the transient (measured 0.5 %)
    assert 15 < s["peak_friction_deg"] < 35 and 0 < s["dilation_deg"] < 30  # dense frictional discs
    assert s["energy_balance_error"] < 0.01  # PeriTriaxController's work closes the balance (measured 0.13 %)
    h = rows(discs)
    assert h[-1]["eps1"] >= 0.02 and all(r["eps2"] == 0 for r in h)
    # the cell's axial length follows exp(-rate t), rate of I = 1e-3 at p = sigma_3, to the rounding
    rate = 1e-3 * math.sqrt(100e3 / 2650.0) / 1e-3
    t, e = np.array([r["time"] for r in h]), np.array([r["eps1"] for r in h])
    slope = np.polyfit(t[1:], np.log(1 - e[1:]), 1)[0]
    assert -slope == pytest.approx(rate, rel=1e-4)
    assert s["inertial_number_max"] == pytest.approx(1e-3, rel=0.02)
    # eps_v is the cell's volume change; the sample volume is area x thickness d50
    v = np.array([r["volume"] for r in h])
    assert np.allclose([r["eps_v"] for r in h], 1 - v / v[0] * (1 - h[0]["eps_v"]), rtol=0, atol=1e-9)
    d = snapshot.load(sorted(discs.glob("snap_*.npz"))[-1])
    cell = d["cell_hsize"]
    assert int(d["periodic"]) == 1 and len(d["wall_id"]) == 0
    assert float(d["volume"]) == pytest.approx(cell[0, 0] * cell[1, 1] * 1e-3, rel=1e-12)
    assert cell[2, 2] > 2.1 * 2 * d["sphere_radius"].max()  # the z period: no disc touches its own image
    assert np.all(d["particle_pos"][:, 2] == 0)  # one layer: z translation blocked


def test_history_stress_is_yades_and_a_snapshot_reproduces_it_with_periodic_branches(discs):
    h = rows(discs)
    micro = [r for r in h if not math.isnan(r["sxx"])]
    assert len(micro) >= 3 and max(r["getstress_error"] for r in micro) < 1e-9  # our sum with image shifts = getStress
    snaps = sorted(discs.glob("snap_*.npz"))
    checked = 0
    for path in snaps:
        d = snapshot.load(path)
        match = [r for r in h if abs(r["time"] - float(d["time"])) <= 1e-9 * float(d["time"])]
        if not match:
            continue
        r, f = match[0], snapshot.contact_forces(d)
        sigma = stress.love_weber(f, d["contact_sphere_branch"], float(d["volume"]))
        assert sigma[0, 0] == pytest.approx(r["sigma3"], rel=1e-6) and sigma[1, 1] == pytest.approx(r["sigma1"], rel=1e-6)
        assert stress.sample_stress(d)[0, 0] == pytest.approx(r["sigma3"], rel=1e-6)  # discs: centroid = sphere branches
        # contacts across the boundary exist, and without the image shift the sum would be wrong
        plain = d["sphere_pos"][np.searchsorted(d["sphere_id"], d["contact_ids"][:, 1])] - \
            d["sphere_pos"][np.searchsorted(d["sphere_id"], d["contact_ids"][:, 0])]
        across = np.abs(plain - d["contact_sphere_branch"]).max(axis=1) > 0.5 * d["cell_hsize"][0, 0]
        assert across.sum() >= 5
        assert abs(stress.love_weber(f, plain, float(d["volume"]))[0, 0] / r["sigma3"] - 1) > 0.1
        assert np.linalg.norm(d["contact_branch"], axis=1).max() < 1.5e-3  # every branch is one contact long
        checked += 1
    assert checked >= len(snaps) - 1


@pytest.mark.parametrize("header, row, words", [
    ("description mu", "bad -1", "mu = -1.0: must be a float >= 0 and <= 10"),
    ("description strain", "bad 1.5", "strain = 1.5: must be a float > 0 and <= 0.6"),
    ("description dim", "bad 4", "dim = 4: must be one of 2, 3"),
    ("description templates sigma3", "rhombus_1600kPa 'spheres' 1.6e6", "names the shape 'rhombus'"),
    ("description sigma_n", "bad 1e5", "unknown parameter(s) ['sigma_n']"),
])
def test_a_bad_parameter_is_refused_before_anything_is_written(tmp_path, header, row, words):
    table = tmp_path / "case.table"
    table.write_text(f"{header}\n{row}\n")
    res = launcher.run(SCENE, threads=1, timeout=120, cwd=tmp_path,
                       env={"RUNS_ROOT": str(tmp_path / "runs"), "SAMPLES_ROOT": str(tmp_path / "samples"),
                            "YADE_BATCH": f"{table}:2"})
    assert res.returncode == 2, res.stdout[-2000:] + res.stderr[-2000:]
    assert words in res.stderr and "refused before any work" in res.stderr
    assert not (tmp_path / "runs").exists() and not (tmp_path / "samples").exists()


def test_a_run_repeats_to_the_bit_at_one_thread(tmp_path, discs):
    """A fresh sample cache: the preparation and the loading again, the same bits."""
    res, run = periodic(tmp_path, tmp_path / "samples", "tiny")
    assert res.returncode == 0, res.stdout[-3000:]
    a, b = rows(run), rows(discs)
    same = lambda u, v: u == v or (math.isnan(u) and math.isnan(v))  # noqa: E731
    assert len(a) == len(b) and all(same(x[k], y[k]) for x, y in zip(a, b) for k in x if k != "wall_seconds")
    for k in ("snap_001.npz", "snap_004.npz"):
        d, e = snapshot.load(run / k), snapshot.load(discs / k)
        assert all(np.array_equal(d[f], e[f]) for f in snapshot.FIELDS)


def test_a_preparation_stopped_by_a_signal_goes_on_from_where_it_stopped(tmp_path, discs):
    """SIGTERM at the compaction's first progress line saves the partly compacted cell; the rerun
    goes on from that iteration (PeriTriaxController's state is in the saved scene), and its
    sample is one like the uninterrupted run's: not the same bits (YADE saves no potential
    interactions, so the contact list comes back in another order), and its summary says so."""
    env = {**os.environ, "RUNS_ROOT": str(tmp_path), "SAMPLES_ROOT": str(tmp_path / "samples"),
           "YADE_BATCH": f"{TABLE}:{LINES['tiny']}", "PYTHONPATH": str(REPO)}
    first = subprocess.Popen(launcher.yade_command(SCENE), cwd=tmp_path, env=env, stdout=subprocess.PIPE,
                             stderr=subprocess.STDOUT, text=True)
    seen = []
    for text in first.stdout:
        seen.append(text)
        if "preparation: iter" in text:
            break
    first.send_signal(signal.SIGTERM)
    out = "".join(seen) + first.communicate(timeout=120)[0]
    assert first.returncode == 130 and "the partly compacted sample saved" in out, out[-2000:]
    res, run = periodic(tmp_path, tmp_path / "samples", "tiny")
    assert res.returncode == 0 and "goes on with the preparation saved in" in res.stdout, res.stdout[-3000:]
    meta = json.loads(next((tmp_path / "samples").glob("periodic_biaxial-*[0-9a-f].json")).read_text())["sample"]
    (stopped_at,) = meta["prep_resumed_at"]
    assert 0 < stopped_at < meta["prep_iterations"]
    s, t = (json.loads((r / "summary.json").read_text()) for r in (run, discs))
    assert s["status"] == "done" and (s["prep_resumes"], t["prep_resumes"]) == (1, 0)
    # compacted to the same stress: the loading's first row holds sigma_3 as the uninterrupted one does
    assert abs(rows(run)[0]["sigma3"] / 100e3 - 1) < 0.01 and abs(s["porosity0"] - t["porosity0"]) < 0.01


def test_a_run_carried_to_a_fresh_machine_resumes_from_its_pack(tmp_path, discs):
    """Killed after its second checkpoint, the run is packed (studies.carry), its run folder and the
    sample cache deleted (a fresh machine), the pack restored: the rerun resumes from the carried
    state, ends done, and its snapshots from before the stop are the uninterrupted run's bits; the
    loading after it is the same physics (a resume redoes one step: not the same bits)."""
    from studies import carry
    env = {"RUNS_ROOT": str(tmp_path), "SAMPLES_ROOT": str(tmp_path / "samples"), "YADE_BATCH": f"{TABLE}:{LINES['tiny']}",
           "YADE_CASES_INTERRUPT_AFTER": "2"}
    res = launcher.run(SCENE, threads=1, timeout=900, cwd=tmp_path, env=env)
    run = records.table_runs(TABLE, "periodic_biaxial", tmp_path) / "tiny"
    assert res.returncode == 75, res.stdout[-3000:]
    pack = carry.pack(run, tmp_path / "carry" / "tiny", key="k")
    shutil.rmtree(run)
    shutil.rmtree(tmp_path / "samples")
    assert carry.restore(pack, run, "k") == "restored"
    res, run = periodic(tmp_path, tmp_path / "samples", "tiny")
    assert res.returncode == 0 and "resumed from snap_001.yade" in res.stdout, res.stdout[-3000:]
    for k in ("snap_000.npz", "snap_001.npz"):
        d, e = snapshot.load(run / k), snapshot.load(discs / k)
        assert all(np.array_equal(d[f], e[f]) for f in snapshot.FIELDS)
    s, t = (json.loads((r / "summary.json").read_text()) for r in (run, discs))
    assert s["status"] == "done" and s["peak_friction_deg"] == pytest.approx(t["peak_friction_deg"], abs=0.5)
    assert not (tmp_path / "samples").exists() or not list((tmp_path / "samples").glob("*.yade.gz"))  # no sample made


def test_3d_cell_holds_both_lateral_stresses(tmp_path):
    res, run = periodic(tmp_path, tmp_path / "samples", "tiny_3d")
    assert res.returncode == 0, res.stdout[-3000:]
    s = json.loads((run / "summary.json").read_text())
    assert s["status"] == "done" and s["servo_max_error"] < 0.01 and 15 < s["peak_friction_deg"] < 40
    h = rows(run)
    assert max(abs(r["sigma2"] / 100e3 - 1) for r in h if r["x"] > 0.02 * 0.02) < 0.01


def test_the_loading_stops_at_the_first_check_where_a_loose_criterion_holds(tmp_path):
    """stop_at_critical as in the walled scene: thresholds loose enough to hold at the first check
    at x >= critical_from end the loading there (a last snapshot), far before the target."""
    table = tmp_path / "crit.table"
    table.write_text("description templates dim n strain snapshots history_every guard_every safety inertial seed "
                     "critical_from stop_at_critical critical_ratio_rate critical_dilatancy_deg critical_span\n"
                     "crit 'spheres' 2 150 0.4 8 100 5 0.3 1e-2 1 0.1 1 20.0 40.0 0.05\n")
    res, run = periodic(tmp_path, tmp_path / "samples", "crit", table=table, line=2)
    assert res.returncode == 0, res.stdout[-2000:]
    s, h = json.loads((run / "summary.json").read_text()), rows(run)
    assert s["status"] == "done" and s["critical_reached"] and 0.1 <= s["x_end"] < 0.2
    assert (len(h) - 1) % 5 == 0 and h[-6]["x"] < 0.1 <= h[-1]["x"]  # the first check past critical_from
    snaps = sorted(run.glob("snap_*.npz"))
    assert json.loads((run / "checkpoint.json").read_text())["state_file"] == snaps[-1].name.replace(".npz", ".yade")
