"""Tiny drained biaxial tests (yade_cases/tables/biaxial_tiny.table): 150 particles, 2 % axial strain.

Discs, disc clumps of seed 2's rhombus, and 3D spheres run to the end with sensible friction
angles, YADE's stress controller holds sigma_3 within 1 % and the axial strain follows the rate
asked, the history's stresses equal YADE's getStress, a killed run resumes, a cached sample gives
the same run, and an unstable run stops by its guard.
"""
import csv
import json
import math
import shutil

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


@pytest.fixture(scope="module")
def samples(tmp_path_factory):
    """One sample cache for the module: runs sharing a sample do not rebuild it."""
    return tmp_path_factory.mktemp("samples")


def biaxial(runs, samples, name, table=TABLE, line=None, extra_env=None):
    env = {"RUNS_ROOT": str(runs), "SAMPLES_ROOT": str(samples), "YADE_BATCH": f"{table}:{line or LINES[name]}",
           **(extra_env or {})}
    res = launcher.run(REPO / "yade_cases" / "biaxial.py", threads=1, timeout=900, cwd=runs, env=env)
    return res, records.table_runs(table, "biaxial", runs) / name


def rows(run):
    with open(run / "history.csv") as f:
        return [{k: float(v) for k, v in r.items()} for r in csv.DictReader(f)]


@pytest.fixture(scope="module")
def discs(tmp_path_factory, samples):
    runs = tmp_path_factory.mktemp("runs")
    res, run = biaxial(runs, samples, "tiny")
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]
    return run


def test_tiny_biaxial_of_discs(discs):
    summary = json.loads((discs / "summary.json").read_text())
    assert summary["status"] == "done"
    assert 15 < summary["peak_friction_deg"] < 35  # frictional discs (mu = 0.5) in 2D
    assert summary["end_friction_deg"] <= summary["peak_friction_deg"]
    assert summary["critical_reached"] != math.isnan(summary["critical_friction_deg"])  # critical values only when reached
    assert 0 < summary["dilation_deg"] < 30  # a dense sample dilates
    assert summary["servo_max_error"] < 0.01  # the controller holds sigma_3 within 1 % through shearing
    assert (summary["scene"], summary["kind"], summary["confining_stress_pa"], summary["shape"], summary["seed"]) == \
        ("biaxial", "biaxial", 100e3, "spheres", 1)
    assert summary["inertial_number_max"] < 1.01e-3 and summary["mean_overlap_over_d50"] < 0.005
    # energy: boundary work = elastic + friction + damping + kinetic, closed to 1 % (measured 0.04 %)
    assert summary["energy_balance_error"] < 0.01 and summary["kinetic_energy_ratio_max"] < 1e-3
    h = rows(discs)
    assert h[-1]["energy_friction"] > 0 and h[-1]["energy_damping"] > 0 and h[-1]["boundary_work"] > 0
    assert h[-1]["eps1"] >= 0.02
    assert max(abs(r["sigma3"] / 100e3 - 1) for r in h) == pytest.approx(summary["servo_max_error_transient"])
    # the axial walls move at the true strain rate of I = 1e-3: ln(1 - eps1) falls linearly in time
    rate = 1e-3 * math.sqrt(100e3 / 2650.0) / 1e-3
    t, e = np.array([r["time"] for r in h]), np.array([r["eps1"] for r in h])
    slope = np.polyfit(t[len(t) // 3:], np.log(1 - e[len(t) // 3:]), 1)[0]
    assert -slope == pytest.approx(rate, rel=0.01)
    assert h[-1]["x"] == h[-1]["eps1"] and summary["inertial_number_max"] == pytest.approx(1e-3, rel=0.02)
    # the history's internal stress (our Love-Weber sum) equals YADE's getStress on the same volume,
    # on the rows that measure it (every micro_every-th row and the last)
    micro = [r for r in h if not math.isnan(r["sxx"])]
    assert len(micro) >= 4 and max(r["getstress_error"] for r in micro) < 1e-9
    # and the sample stress (centroid branches + boundary contacts) balances the walls' stresses
    quiet = [r for r in micro if r["eps1"] > 0.005]
    assert np.median([abs(r["sxx"] / r["sigma3"] - 1) for r in quiet]) < 0.03
    assert np.median([abs(r["syy"] / r["sigma1"] - 1) for r in quiet]) < 0.03
    for k in ("params.json", "provenance.json", "snap_000.yade"):
        assert (discs / k).is_file()
    d = snapshot.load(sorted(discs.glob("snap_*.npz"))[-1])
    sigma = stress.sample_stress(d)
    assert sigma[0, 0] == pytest.approx(h[-1]["sxx"], rel=0.03)


@pytest.fixture(scope="module")
def rhombus(tmp_path_factory, samples):
    res, run = biaxial(tmp_path_factory.mktemp("runs"), samples, "tiny_rhombus")
    assert res.returncode == 0, res.stdout[-3000:]
    return run


def test_disc_clumps_of_the_rhombus_are_stronger_than_discs(rhombus, discs):
    run = rhombus
    summary = json.loads((run / "summary.json").read_text())
    disc = json.loads((discs / "summary.json").read_text())
    assert summary["status"] == "done" and summary["servo_max_error"] < 0.01
    # interlocking angular grains: 32.7 against 28.0 degrees at 2 % strain (measured with YADE's
    # stress controller, both axial walls moving; 150 particles, one seed)
    assert summary["peak_friction_deg"] > disc["peak_friction_deg"] + 3
    assert summary["peak_friction_deg"] < 50
    d = snapshot.load(sorted(run.glob("snap_*.npz"))[-1])
    assert len(set(d["sphere_clump"])) == 150 < len(d["sphere_clump"])  # clumps of several discs


def test_3d_variant_holds_both_lateral_stresses(tmp_path, samples):
    res, run = biaxial(tmp_path, samples, "tiny_3d")
    assert res.returncode == 0, res.stdout[-3000:]
    summary = json.loads((run / "summary.json").read_text())
    assert summary["status"] == "done" and summary["servo_max_error"] < 0.01
    assert 10 < summary["peak_friction_deg"] < 35
    h = rows(run)
    assert max(abs(r["sigma2"] / 100e3 - 1) for r in h if r["x"] > 0.02 * 0.02) < 0.01


def test_a_killed_run_resumes_and_a_cached_sample_repeats_the_run(tmp_path, samples, discs):
    env = {"YADE_CASES_INTERRUPT_AFTER": "2"}
    res, run = biaxial(tmp_path, samples, "tiny", extra_env=env)
    assert res.returncode == 75 and not (run / "summary.json").exists()  # killed after checkpoint 2
    assert json.loads((run / "checkpoint.json").read_text())["state_file"] == "snap_001.yade"
    res, run = biaxial(tmp_path, samples, "tiny")
    assert res.returncode == 0 and "resumed from snap_001.yade" in res.stdout
    resumed, whole = (json.loads((r / "summary.json").read_text()) for r in (run, discs))
    assert resumed["status"] == "done" and resumed["sample_cache"] == "hit"
    # the run after the checkpoint is the same physics (one step is redone), not the same bits
    assert resumed["peak_friction_deg"] == pytest.approx(whole["peak_friction_deg"], abs=0.5)
    res, again = biaxial(tmp_path, samples, "tiny")
    assert res.returncode == 0 and "already done" in res.stdout
    # the same sample from the cache gives exactly the run that built it
    shutil.rmtree(run)
    res, run = biaxial(tmp_path, samples, "tiny")
    cached = json.loads((run / "summary.json").read_text())
    assert cached["sample_cache"] == "hit" and whole["sample_cache"] == "miss"
    assert cached["peak_friction_deg"] == whole["peak_friction_deg"]
    np.testing.assert_array_equal(snapshot.load(run / "snap_003.npz")["particle_pos"],
                                  snapshot.load(discs / "snap_003.npz")["particle_pos"])


def test_a_resumed_servo_follows_the_uninterrupted_one(run_yade, discs):
    """TriaxialStressController does not save its wall stiffnesses: reloaded as saved, its walls
    lurch (29 % measured on 150 discs); the resume's first step sums them anew (0.75 %)."""
    res = run_yade("yade_cases/resume_check.py", discs)
    assert res["walls"] == 4  # the two lateral and the two axial walls carry the sample
    assert res["raw"] > 0.05  # what the resume has to mend (YADE 2023.02a)
    assert res["resumed"] < 0.02


def test_a_run_that_never_settles_stops_in_its_preparation(tmp_path, samples):
    res, run = biaxial(tmp_path, samples, "tiny_unstable")  # 2000 steps cannot compact the cloud
    assert res.returncode == 3, res.stdout[-3000:]
    summary = json.loads((run / "summary.json").read_text())
    assert summary["status"].startswith("stopped in preparation") and "prep_max_iterations = 2000" in summary["status"]


def test_an_extreme_run_stops_by_its_guard_and_keeps_its_last_good_state(tmp_path, samples):
    res, run = biaxial(tmp_path, samples, "tiny_extreme_rate")  # inertial number 0.5: the top wall rams the sample
    assert res.returncode == 3, res.stdout[-3000:]
    summary = json.loads((run / "summary.json").read_text())
    assert summary["status"].startswith("stopped at iteration") and "exceeds the limit" in summary["status"]
    ck = json.loads((run / "checkpoint.json").read_text())
    assert (run / ck["state_file"]).is_file() and snapshot.load(run / ck["state_file"].replace(".yade", ".npz"))


def test_analysis_and_figures_of_the_tiny_runs(tmp_path, discs, rhombus):
    """scripts/analyze writes the contract's columns; the exact 2D SFF form is within 10 % of the
    contacts' q/p from 1 % strain on (15 % at 0.5 %); every figure script writes its figure."""
    import subprocess
    study, seed2 = tmp_path / "study", tmp_path / "seed2"
    for src, name in ((discs, "discs_100kPa"), (rhombus, "rhombus_100kPa")):
        shutil.copytree(src, study / name)
    shutil.copytree(rhombus, seed2 / "rhombus_100kPa")  # friction against shape: seed 2's shapes only
    res = subprocess.run([str(REPO / "scripts/figures"), str(study), "--out", str(tmp_path / "out"),
                          "curves", "anisotropies", "sff", "force_pdf", "strong_network", "localisation", "porosity"],
                         capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr[-3000:]
    res = subprocess.run([str(REPO / "scripts/figures"), str(seed2), "--out", str(tmp_path / "out"), "friction_vs_shape"],
                         capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr[-3000:]
    for name in ("discs_100kPa", "rhombus_100kPa"):
        rows = rows_of(study / name / "analysis.csv")
        assert {"strain", "p", "q", "stress_ratio_contacts", "a_c", "a_n", "a_t", "a_l", "sff_first_order", "sff_exact",
                "z", "strong_fraction", "sliding_fraction"} <= set(rows[0])
        # the exact form assumes second-harmonic distributions: at the first loaded snapshot (0.5 %) the rhombus'
        # force anisotropy is already 0.54 over 281 contacts and the form read 10.4 % low (2026-12-25, once the 2D
        # step came from the free degrees of freedom); from 1 % on both runs stay within 5 %
        assert rows[1]["sff_exact"] == pytest.approx(rows[1]["stress_ratio_contacts"], rel=0.15)
        for r in rows[2:]:
            assert r["sff_exact"] == pytest.approx(r["stress_ratio_contacts"], rel=0.1)
        a = json.loads((study / name / "analysis.json").read_text())
        # from the history as written (10 significant digits), the same as the scene's summary
        assert a["peak_friction_deg"] == pytest.approx(json.loads((study / name / "summary.json").read_text())["peak_friction_deg"], rel=1e-8)
    manifest = json.loads((tmp_path / "out" / "manifest.json").read_text())
    assert len(manifest) == 8 and all((tmp_path / "out" / k).stat().st_size > 5000 for k in manifest)
    with open(tmp_path / "out" / "fig_porosity.csv") as f:  # the analysis' columns, as plotted
        plotted = [float(r["porosity_central"]) for r in csv.DictReader(f) if r["run"] == "discs_100kPa"]
    assert plotted == pytest.approx([r["porosity_central"] for r in rows_of(study / "discs_100kPa" / "analysis.csv")])


def test_analyze_and_summarise_go_on_past_a_corrupt_snapshot_and_a_crashed_run(tmp_path, discs):
    """Batches fail alone (issue 14): a truncated snapshot and a run that crashed before its summary
    are listed on stderr and in failures.csv, the good run is analysed, the exit status is 1."""
    from analysis import analyze, study_summary
    study = tmp_path / "study"
    for name in ("a_corrupt", "b_good"):
        shutil.copytree(discs, study / name, ignore=shutil.ignore_patterns("analysis.*"))
    snap = sorted((study / "a_corrupt").glob("snap_*.npz"))[1]
    snap.write_bytes(snap.read_bytes()[:100])
    (study / "a_crashed").mkdir()
    shutil.copy(discs / "params.json", study / "a_crashed")
    assert analyze.main([str(study / n) for n in ("a_corrupt", "a_crashed", "b_good")]) == 1
    assert len(rows_of(study / "b_good" / "analysis.csv")) == len(list(discs.glob("snap_*.npz")))
    fails = {r["item"]: r["reason"] for r in csv.DictReader(open(study / "failures.csv"))}
    assert set(fails) == {str(study / "a_corrupt"), str(study / "a_crashed")}
    assert f"{snap}: unreadable snapshot (BadZipFile" in fails[str(study / "a_corrupt")]
    assert "summary.json is missing" in fails[str(study / "a_crashed")]
    assert study_summary.main([str(study), "--out", str(tmp_path / "out")]) == 1
    assert [r["run"] for r in csv.DictReader(open(tmp_path / "out" / "summary.csv"))] == ["a_corrupt", "b_good"]
    assert [r["item"] for r in csv.DictReader(open(tmp_path / "out" / "failures.csv"))] == [str(study / "a_crashed")]


def rows_of(path):
    with open(path) as f:
        return [{k: (float(v) if k != "snapshot" else v) for k, v in r.items()} for r in csv.DictReader(f)]


def test_benchmark_mode_times_the_scene_with_and_without_our_python_engines(tmp_path, samples, discs):
    res, run = biaxial(tmp_path, samples, "tiny", extra_env={"YADE_CASES_BENCHMARK": "300"})
    assert res.returncode == 0, res.stdout[-3000:]
    line = [ln for ln in res.stdout.splitlines() if ln.startswith("BENCHMARK ")][-1]
    b = json.loads(line[len("BENCHMARK "):])
    assert b["particles"] == 150 and b["steps"] == 300 and b["threads"] == 1
    assert b["ours_particle_steps_per_s"] > 0 and b["yade_only_particle_steps_per_s"] > 0
    assert b["ratio_to_yade_only"] == pytest.approx(b["ours_particle_steps_per_s"] / b["yade_only_particle_steps_per_s"])
    # the cost study's time steps: ours is the scene's; YADE's examples' rules are measured here
    assert b["dt"] > 0 and b["dt_pwave_half"] > 0 and b["dt_gst_08"] > 0 and b["dt_gst_08"] != b["dt"]
    assert 0 < b["steps_needed"] and b["setup_seconds"] > 0
    # where a step's time goes: every engine of the scene (YADE's timing), the shares summing to 1;
    # 150 discs are 150 bodies (a sphere each, no clump), and the contacts cost more than resetting forces
    shares = b["engine_shares"]
    assert {"ForceResetter", "InsertionSortCollider", "InteractionLoop", "NewtonIntegrator", "PyRunner"} <= set(shares)
    assert sum(shares.values()) == pytest.approx(1.0) and shares["InteractionLoop"] > shares["ForceResetter"]
    assert b["bodies"] == 150 + 6  # and the six walls of the box (TriaxialStressController's, the 2D front and back too)
    assert not (run / "summary.json").exists()  # a benchmark writes no result


def test_a_shearing_only_setting_starts_from_the_same_prepared_sample(tmp_path, samples, discs):
    """The convergence study's paired mode: prep_safety / prep_damping hold the preparation, so a
    run with another time step and damping loads the same cached sample as the default run
    (prepared at safety 0.3, damping 0.2) and shears with its own step (the time stepper moves to
    it at most 5 % per update)."""
    table = tmp_path / "paired.table"
    table.write_text("description templates dim n strain snapshots history_every safety damping prep_safety prep_damping\n"
                     "tiny 'spheres' 2 150 0.02 4 100 0.6 0.1 0.3 0.2\n")
    res, run = biaxial(tmp_path, samples, "tiny", table=table, line=2)
    assert res.returncode == 0, res.stdout[-3000:]
    mine = json.loads((run / "checkpoint.json").read_text())["state"]["sample"]
    default = json.loads((discs / "checkpoint.json").read_text())["state"]["sample"]
    assert mine["cache"] == "hit" and mine["sample_file"] == default["sample_file"]
    s, d = (json.loads((r / "summary.json").read_text()) for r in (run, discs))
    assert s["safety"] == 0.6 and s["dt"] == pytest.approx(2 * d["dt"], rel=0.05)  # the step scales with the safety


def test_the_vtk_export_of_a_real_run_reads_back_equal(tmp_path, rhombus):
    """scripts/export-vtk's files of the tiny rhombus run: one set per snapshot, counts and values
    as in the snapshots (clumps of several spheres, contacts, four walls)."""
    import meshio

    from analysis import vtk_files
    res = vtk_files.export_run(rhombus, tmp_path / "vtk")
    snaps = sorted(rhombus.glob("snap_*.npz"))
    assert len(res["spheres"]) == len(snaps) + 1
    d = snapshot.load(snaps[-1])
    sp = meshio.read(res["spheres"][-2])
    assert np.allclose(sp.points, d["sphere_pos"]) and np.array_equal(sp.point_data["clump_id"], d["sphere_clump"])
    assert len(set(d["sphere_clump"])) < len(d["sphere_id"])  # clumps of several spheres
    co = meshio.read(res["contacts"][-2])
    assert len(co.cells_dict["line"]) == len(d["contact_fn"]) > 0 and np.allclose(co.cell_data["fn"][0], d["contact_fn"])
    assert len(meshio.read(res["walls"][-2]).cells_dict["quad"]) == len(d["wall_id"]) == 4


def test_our_runners_never_change_the_trajectory(tmp_path, samples, discs):
    """Python runs only at its own cadence and only reads the scene (the control is YADE's, every
    step): the same line with history rows twice as often gives, at the rows the two share, the
    same state to the history's 10 digits, so the cadence k moves no result."""
    table = tmp_path / "cadence.table"
    table.write_text("description templates dim n strain snapshots history_every crosscheck safety inertial "
                     "prep_max_iterations seed\n"
                     "tiny 'spheres' 2 150 0.02 4 50 1 0.3 1e-3 2000000 1\n")
    res, run = biaxial(tmp_path, samples, "tiny", table=table, line=2)
    assert res.returncode == 0, res.stdout[-3000:]
    fine = {r["time"]: r for r in rows(run)}
    coarse = rows(discs)
    shared = [r for r in coarse if r["time"] in fine]
    assert len(shared) >= len(coarse) - 2  # every row of the coarse history but the first and last
    for r in shared:
        for k in ("eps1", "eps3", "sigma1", "sigma3", "volume", "unbalanced"):
            assert fine[r["time"]][k] == r[k], (k, r["time"])


def test_a_finished_run_goes_on_to_a_longer_strain_and_another_change_is_refused(tmp_path, samples, discs):
    """The line of a finished run asks for 3 % instead of 2 % (and 6 snapshots instead of 4, the
    same spacing): the run goes on from its final state, the same sample, its first 2 % kept as
    they were; the provenance names what it was extended from. A finished run whose line changed
    otherwise (the friction) is refused, and left as it was."""
    cells = dict(zip(TABLE.read_text().splitlines()[1].split(), TABLE.read_text().splitlines()[LINES["tiny"] - 1].split()))
    table = tmp_path / TABLE.name  # the run folder is RUNS_ROOT/biaxial/<table stem>/<description>: the discs' own
    longer = {**cells, "strain": "0.03", "snapshots": "6"}
    table.write_text(" ".join(longer) + "\n" + " ".join(longer.values()) + "\n")
    run = records.table_runs(TABLE, "biaxial", tmp_path) / "tiny"
    shutil.copytree(discs, run)
    before = rows(run)
    res, _ = biaxial(tmp_path, samples, "tiny", table=table, line=2)
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]
    assert "extending the run (snapshots 4 -> 6, strain 0.02 -> 0.03)" in res.stdout
    after = rows(run)
    table_of = lambda h: np.array([list(r.values()) for r in h])  # noqa: E731
    np.testing.assert_array_equal(table_of(after[:len(before)]), table_of(before))  # NaN cells too
    assert list(after[0]) == list(before[0]) and after[-1]["x"] >= 0.03 > before[-1]["x"] >= 0.02
    assert after[len(before)]["wall_seconds"] >= before[-1]["wall_seconds"]  # the cost goes on
    assert json.loads((run / "summary.json").read_text())["status"] == "done"
    assert json.loads((run / "params.json").read_text())["strain"] == 0.03
    prov = json.loads((run / "provenance.json").read_text())
    old_git = json.loads((discs / "provenance.json").read_text())["git"]
    assert prov["extended_from"] == [{"snapshots": 4, "strain": 0.02, "git": old_git}] and prov["yade"]["resumed"]
    snaps = sorted(run.glob("snap_*.npz"))
    assert len(snaps) == 7 and snapshot.load(snaps[4])["particle_pos"].tolist() == \
        snapshot.load(discs / "snap_004.npz")["particle_pos"].tolist()  # the old end, untouched
    res, _ = biaxial(tmp_path, samples, "tiny", table=table, line=2)
    assert res.returncode == 0 and "already done" in res.stdout
    table.write_text(" ".join(longer) + " mu\n" + " ".join(longer.values()) + " 0.3\n")
    kept = (run / "summary.json").read_text()
    res, _ = biaxial(tmp_path, samples, "tiny", table=table, line=2)
    assert res.returncode != 0 and "holds a finished run whose parameters ['mu'] differ" in res.stderr
    assert (run / "summary.json").read_text() == kept
    np.testing.assert_array_equal(table_of(rows(run)), table_of(after))


def test_an_unfinished_run_goes_on_to_the_longer_strain_its_line_now_asks(tmp_path, samples):
    """Killed after its second checkpoint at 2 %, the line then changed to 3 %: the rerun resumes
    from that checkpoint to the new end (a study table lengthened while its runs were stopped)."""
    lines = TABLE.read_text().splitlines()
    cells = dict(zip(lines[1].split(), lines[LINES["tiny"] - 1].split()))
    table = tmp_path / TABLE.name
    table.write_text(" ".join(cells) + "\n" + " ".join(cells.values()) + "\n")
    res, run = biaxial(tmp_path, samples, "tiny", table=table, line=2, extra_env={"YADE_CASES_INTERRUPT_AFTER": "2"})
    assert res.returncode == 75
    longer = {**cells, "strain": "0.03", "snapshots": "6"}
    table.write_text(" ".join(longer) + "\n" + " ".join(longer.values()) + "\n")
    res, _ = biaxial(tmp_path, samples, "tiny", table=table, line=2)
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]
    assert "extending the run (snapshots 4 -> 6, strain 0.02 -> 0.03) from snap_001.yade" in res.stdout
    assert json.loads((run / "summary.json").read_text())["status"] == "done" and rows(run)[-1]["x"] >= 0.03
    assert json.loads((run / "provenance.json").read_text())["extended_from"][0]["strain"] == 0.02


def test_a_line_that_continues_another_table_takes_its_finished_run_on_and_leaves_it_as_it_was(tmp_path, samples, discs):
    """A table whose line continues biaxial_tiny's run ``tiny`` to 3 %: a copy of that finished run
    goes on from its end (the same sample, paired) and the source is untouched; the provenance
    names the table it came from. A line that changes more than the loading is refused before any
    copy; without the source on this machine the line runs whole and says so."""
    source = records.table_runs(TABLE, "biaxial", tmp_path) / "tiny"
    shutil.copytree(discs, source)
    kept = {p.name: p.read_bytes() for p in source.iterdir() if p.is_file()}
    shutil.copy(TABLE, tmp_path / TABLE.name)  # the continued table, beside the line's
    lines = TABLE.read_text().splitlines()
    cells = {**dict(zip(lines[1].split(), lines[LINES["tiny"] - 1].split())), "strain": "0.03", "snapshots": "6",
             "continues": "'biaxial_tiny'"}
    table = tmp_path / "tiny_longer.table"
    table.write_text(" ".join(cells) + " mu\n" + " ".join(cells.values()) + " 0.3\n")
    res, run = biaxial(tmp_path, samples, "tiny", table=table, line=2)
    assert res.returncode != 0 and "parameters ['mu'] differ from that run's" in res.stderr and not run.exists()
    table.write_text(" ".join(cells) + "\n" + " ".join(cells.values()) + "\n")
    res, run = biaxial(tmp_path, samples, "tiny", table=table, line=2)
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]
    assert "took over the finished run" in res.stdout and "extending the run (snapshots 4 -> 6, strain 0.02 -> 0.03)" in res.stdout
    before, after = rows(source), rows(run)
    np.testing.assert_array_equal([list(r.values()) for r in after[:len(before)]], [list(r.values()) for r in before])
    assert after[-1]["x"] >= 0.03
    assert json.loads((run / "params.json").read_text())["table"] == "tiny_longer"
    old_git = json.loads((discs / "provenance.json").read_text())["git"]
    assert json.loads((run / "provenance.json").read_text())["extended_from"] == [
        {"table": "biaxial_tiny", "snapshots": 4, "strain": 0.02, "git": old_git}]
    assert {p.name: p.read_bytes() for p in source.iterdir() if p.is_file()} == kept
    res, _ = biaxial(tmp_path, samples, "tiny", table=table, line=2)
    assert res.returncode == 0 and "already done" in res.stdout
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    shutil.copy(TABLE, elsewhere / TABLE.name)
    shutil.copy(table, elsewhere / table.name)
    res, run = biaxial(elsewhere, samples, "tiny", table=elsewhere / table.name, line=2)
    assert res.returncode == 0 and "which is not in" in res.stdout and "runs whole" in res.stdout
    assert "extended_from" not in json.loads((run / "provenance.json").read_text()) and rows(run)[-1]["x"] >= 0.03
