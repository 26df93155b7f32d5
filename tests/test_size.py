"""Sample-size convergence on constructed series with known answers."""
import math

import numpy as np
import pytest

from analysis import intervals, runs, size


def series(phi_inf, c, sizes, seeds, sd, seed=0):
    rng = np.random.default_rng(seed)
    return [{"n": n, "peak_friction_deg": phi_inf + c / math.sqrt(n) + sd * rng.standard_normal(),
             "critical_friction_deg": phi_inf - 8 + 0.5 * c / math.sqrt(n) + sd * rng.standard_normal()}
            for n in sizes for _ in range(seeds)]


def test_exact_line_is_extrapolated_exactly():
    rows = [{"n": n, "peak_friction_deg": 30 + 40 / math.sqrt(n) + d} for n in (400, 800, 1600, 3200) for d in (-0.1, 0.1)]
    got = size.extrapolate(size.by_size(rows, "peak_friction_deg"))
    assert got["phi_inf"] == pytest.approx(30.0) and got["slope"] == pytest.approx(40.0) and got["sizes"] == 4
    assert 0 < got["phi_inf_half_width"] < 2  # the seeds' 0.14-degree scatter, carried to 1/sqrt(N) = 0


def test_the_interval_of_phi_inf_covers_the_truth_at_about_its_level():
    hits = 0
    for s in range(200):
        rows = series(30.0, 60.0, (400, 800, 1600, 3200), 3, 0.8, seed=s)
        e = size.extrapolate(size.by_size(rows, "peak_friction_deg"))
        hits += abs(e["phi_inf"] - 30.0) <= e["phi_inf_half_width"]
    assert 0.9 <= hits / 200 <= 1.0


def test_steps_use_welch_intervals_and_the_verdict_needs_the_whole_interval():
    rows = [{"n": 400, "peak_friction_deg": v, "critical_friction_deg": v} for v in (30.0, 31.0, 32.0)] + \
           [{"n": 800, "peak_friction_deg": v, "critical_friction_deg": v} for v in (30.2, 30.4, 30.6)]
    cells = size.by_size(rows, "peak_friction_deg")
    (st,) = size.steps(cells)
    va, vb = 1.0 / 3, 0.04 / 3
    dof = (va + vb) ** 2 / (va ** 2 / 2 + vb ** 2 / 2)
    assert st["change"] == pytest.approx(-0.6) and st["half_width"] == pytest.approx(intervals.t_quantile(dof) * math.sqrt(va + vb))
    verdict = size.study_size(rows)
    assert verdict["peak_friction_deg"]["provisional_at"] is None  # a 0.6 degree move > 0.5
    assert verdict["critical_friction_deg"]["provisional_at"] == 400  # 0.6 < 1 degree, but the interval is wide
    assert verdict["critical_friction_deg"]["converged_at"] is None and verdict["converged_at"] is None


def test_a_converged_series_is_found_at_its_first_flat_step():
    rows = series(30.0, 0.0, (400, 800, 1600), 20, 0.2, seed=1)
    for r in rows:  # a real size effect below 800: +3 degrees at 400
        r["peak_friction_deg"] += 3.0 * (r["n"] == 400)
    v = size.study_size(rows)
    assert v["peak_friction_deg"]["converged_at"] == 800 and v["critical_friction_deg"]["converged_at"] == 400
    assert v["converged_at"] == 800


def test_the_size_report_of_constructed_run_folders(tmp_path):
    """python -m analysis.size on run folders with known angles: per-size means and intervals, a
    critical angle only from runs that reached it, the end window from all, the verdict and the outputs."""
    import csv
    import json
    truth = {400: 40.0, 800: 38.0, 1600: 37.0, 3200: 36.8}
    for n, phi in truth.items():
        for k, d in enumerate((-0.1, 0.0, 0.1), 1):
            f = tmp_path / "runs" / f"rhombus_n{n}_s{k}"
            f.mkdir(parents=True)
            (f / "params.json").write_text(json.dumps({"scene": "biaxial", "kind": "biaxial", "confining_stress_pa": 1.6e6,
                                                       "shape": "seed2_rhombus", "seed": k, "n": n}))
            reached = not (n == 400 and k == 1)  # one run of the smallest size never reached it
            (f / "summary.json").write_text(json.dumps({
                "status": "done", "n_particles": n, "peak_friction_deg": phi + d, "critical_reached": reached,
                "critical_friction_deg": phi - 10 + d if reached else 99.0,
                "end_friction_deg": phi - 12 + d + 3.0 * (n == 3200)}))  # every run has an end window
            (f / "history.csv").write_text("x,stress_ratio,eps_v\n0,0,0\n")
    assert size.main([str(tmp_path / "runs"), "--out", str(tmp_path / "out")]) == 0
    rows = {(r["output"], int(r["particles"])): r for r in csv.DictReader(open(tmp_path / "out" / "size.csv"))}
    assert float(rows[("peak_friction_deg", 800)]["mean"]) == pytest.approx(38.0)
    assert float(rows[("peak_friction_deg", 800)]["half_width"]) == pytest.approx(intervals.t_quantile(2) * 0.1 / math.sqrt(3))
    crit = rows[("critical_friction_deg", 400)]
    assert int(crit["seeds"]) == 2 and float(crit["mean"]) == pytest.approx(30.05)  # the 99 of the unreached run is left out
    res = json.loads((tmp_path / "out" / "size.json").read_text())[0]
    # steps -2.0, -1.0, -0.2 (Welch half-width 0.23): within 0.5 (peak) and 1 (critical) with the interval from 1600 on
    assert res["peak_friction_deg"]["converged_at"] == 1600 and res["converged_at"] == 1600
    # the end window counts every run (the unreached one too) and stays outside the verdict: its
    # jump of +2.8 at 3200 leaves it unconverged while the verdict holds at 1600
    assert int(rows[("end_friction_deg", 400)]["seeds"]) == 3 and float(rows[("end_friction_deg", 400)]["mean"]) == pytest.approx(28.0)
    assert res["end_friction_deg"]["converged_at"] is None and res["end_friction_deg"]["provisional_at"] == 800
    assert "end window (not critical)" in (tmp_path / "out" / "size.md").read_text()
    assert "rhombus" in (tmp_path / "out" / "size.md").read_text()
    assert (tmp_path / "out" / "fig_size.png").stat().st_size > 10_000


def test_a_3d_series_is_extrapolated_in_the_cube_root_and_a_box_series_takes_its_own_tolerance():
    rows = [{"n": n, "peak_friction_deg": 30 + 20 * n ** (-1 / 3) + d} for n in (500, 2000, 8000, 32000) for d in (-0.1, 0.1)]
    got = size.extrapolate(size.by_size(rows, "peak_friction_deg"), dim=3)
    assert got["phi_inf"] == pytest.approx(30.0) and got["slope"] == pytest.approx(20.0)
    # steps -0.93, -0.59, -0.37 (20 x the drop of N^-1/3), each with a Welch half-width of 0.61 (two seeds a
    # size): within 1 degree with the interval only from 8000 to 32000, never within the biaxial 0.5
    crit = [dict(r, critical_friction_deg=r["peak_friction_deg"] - 8) for r in rows]
    assert size.study_size(crit, dim=3)["peak_friction_deg"]["converged_at"] is None
    box = size.study_size(crit, tolerance={"peak_friction_deg": 1.0}, dim=3)["peak_friction_deg"]
    assert box["tolerance_deg"] == 1.0 and box["converged_at"] == 8000


def test_the_verdict_in_words_says_when_a_series_has_one_size():
    assert size.verdict(size.study_size(series(30.0, 60.0, (800,), 3, 0.5))) == "one size (no step judged)"
    assert size.verdict(size.study_size(series(30.0, 60.0, (400, 800), 3, 0.5))) == "not converged"
    exact = [{"n": n, "peak_friction_deg": 30.0 + d, "critical_friction_deg": 22.0 + d}
             for n in (400, 800, 1600) for d in (-0.05, 0.0, 0.05)]
    assert size.verdict(size.study_size(exact)) == "400"  # no move beyond the seeds' 0.05 degrees


def test_three_sizes_give_an_interval_that_covers_at_its_level_with_the_seeds_degrees_of_freedom():
    """With three sizes the residuals have one degree of freedom (t = 12.7); the seeds' variances
    carry many more (Welch-Satterthwaite), so the interval is a few degrees, and still covers the
    truth about 95 % of the time, with the scatter constant or falling as 1 / sqrt(N)."""
    for falling in (False, True):
        hits, widths = 0, []
        for s in range(400):
            rng = np.random.default_rng(s)
            rows = [{"n": n, "peak_friction_deg": 30 + 60 / math.sqrt(n)
                     + 1.2 * (math.sqrt(400 / n) if falling else 1.0) * rng.standard_normal()}
                    for n in (400, 800, 1600) for _ in range(3)]
            e = size.extrapolate(size.by_size(rows, "peak_friction_deg"))
            hits += abs(e["phi_inf"] - 30.0) <= e["phi_inf_half_width"]
            widths.append(e["phi_inf_half_width"])
        assert 0.92 <= hits / 400 <= 0.99
        assert np.median(widths) < 6.0  # t(1) on the same series: about 18


def test_a_line_that_misses_the_means_takes_the_residuals_scale():
    cells = [{"particles": n, "mean": m, "sd": 0.1, "n": 3} for n, m in ((400, 30.0), (800, 32.0), (1600, 30.0))]
    e = size.extrapolate(cells)
    x, y = np.array([400, 800, 1600]) ** -0.5, np.array([30.0, 32.0, 30.0])
    a = np.column_stack([np.ones(3), x])
    coef, res, *_ = np.linalg.lstsq(a, y, rcond=None)  # equal weights: the seeds' scatter is the same
    cov = np.linalg.inv(a.T @ a) * float(res[0])  # the residuals' variance (1 dof), far above 0.1^2 / 3
    l2 = ((np.linalg.inv(a.T @ a) @ a.T)[0]) ** 2
    dof = 2 * l2.sum() ** 2 / np.sum(l2 ** 2)  # Welch-Satterthwaite, three seeds a size
    assert e["misfit"] > 100 and e["dof"] == pytest.approx(dof)
    assert e["phi_inf"] == pytest.approx(coef[0])
    assert e["phi_inf_half_width"] == pytest.approx(intervals.t_quantile(dof) * math.sqrt(cov[0, 0]))


def test_the_interval_moves_smoothly_as_a_mean_crosses_the_lines_scatter():
    def width(middle):
        cells = [{"particles": n, "mean": m, "sd": 1.0, "n": 3} for n, m in ((400, 33.0), (800, middle), (1600, 31.5))]
        return size.extrapolate(cells)["phi_inf_half_width"]
    widths = [width(m) for m in np.linspace(31.0, 33.5, 26)]
    assert max(abs(np.diff(widths))) < 0.2 * min(widths)  # no jump where chi2 per dof passes 1


def test_a_series_over_two_studies_joins_its_sizes_and_refuses_two_scenes_or_one_run_twice(tmp_path, capsys):
    """The cell's sizes spread over two studies (800 and 1600 in one, 2000 in another) make one series:
    its steps are those of the joined seeds; a folder of walled runs beside them, or one run in both
    folders, is refused before anything is written."""
    import json

    def put(folder, name, n, peak, scene="periodic_biaxial"):
        f = tmp_path / folder / "runs" / name
        f.mkdir(parents=True)
        (f / "params.json").write_text(json.dumps({"scene": scene, "kind": "biaxial", "confining_stress_pa": 1.6e6,
                                                   "shape": "seed2_circular", "seed": 1, "n": n}))
        (f / "summary.json").write_text(json.dumps({"status": "done", "n_particles": n, "peak_friction_deg": peak,
                                                    "critical_reached": False, "end_friction_deg": peak - 10}))
        (f / "history.csv").write_text("x,stress_ratio,eps_v\n0,0,0\n")
    for k, d in enumerate((-0.2, 0.0, 0.2), 1):
        put("a", f"n1600_s{k}", 1600, 27.0 + d)
        put("b", f"n2000_s{k}", 2000, 28.0 + 2 * d)
    out = tmp_path / "out"
    assert size.main([str(tmp_path / "a" / "runs"), str(tmp_path / "b" / "runs"), "--out", str(out)]) == 0
    (res,) = json.loads((out / "size.json").read_text())
    (step,) = res["peak_friction_deg"]["steps"]
    assert (step["particles"], step["particles_next"]) == (1600, 2000) and step["change"] == pytest.approx(1.0)
    va, vb = 0.2 ** 2 / 3, 0.4 ** 2 / 3  # the seeds' variances of the means
    dof = (va + vb) ** 2 / (va ** 2 / 2 + vb ** 2 / 2)
    assert step["half_width"] == pytest.approx(intervals.t_quantile(dof) * math.sqrt(va + vb), rel=1e-6)
    assert "a and b" in (out / "size.md").read_text()
    put("walls", "n800_s1", 800, 25.0, scene="biaxial")
    assert size.main([str(tmp_path / "a" / "runs"), str(tmp_path / "walls" / "runs"), "--out", str(tmp_path / "mixed")]) == 2
    assert "one scene" in capsys.readouterr().err and not (tmp_path / "mixed").exists()
    put("c", "n1600_s1", 1600, 27.0)
    assert size.main([str(tmp_path / "a" / "runs"), str(tmp_path / "c" / "runs"), "--out", str(tmp_path / "twice")]) == 2
    assert "in both" in capsys.readouterr().err and not (tmp_path / "twice").exists()


def test_a_run_continued_by_another_table_is_taken_at_its_longest_loading(tmp_path):
    """The same sample in two folders, one run taking the other on (its ``continues`` names the
    other's table): the continuation is kept in its place, whichever folder comes first; a second
    run of one name that continues nothing is still refused."""
    import json

    def put(folder, name, table, strain, peak, continues=None):
        f = tmp_path / folder / name
        f.mkdir(parents=True)
        params = {"scene": "periodic_biaxial", "kind": "biaxial", "shape": "seed2_rhombus", "seed": 1, "n": 2000,
                  "table": table, "strain": strain, **({"continues": continues} if continues else {})}
        (f / "params.json").write_text(json.dumps(params))
        (f / "summary.json").write_text(json.dumps({"status": "done", "n_particles": 2000, "peak_friction_deg": peak}))
        (f / "history.csv").write_text("x,stress_ratio,eps_v\n0,0,0\n")
    put("short", "s1", "paper", 0.4, 41.0)
    put("short", "s2", "paper", 0.4, 40.0)
    put("long", "s1", "longer", 0.6, 41.0, continues="paper")
    for order in (["short", "long"], ["long", "short"]):
        loaded, _, where = size.load_series([str(tmp_path / f) for f in order])
        assert sorted((r["name"], r["params"]["strain"]) for r in loaded) == [("s1", 0.6), ("s2", 0.4)]
        assert sorted(w.relative_to(tmp_path).as_posix() for w in where) == ["long/s1", "short/s2"]
    put("other", "s1", "another", 0.6, 41.0)
    with pytest.raises(runs.RunError, match="neither continues the other"):
        size.load_series([str(tmp_path / "short"), str(tmp_path / "other")])
