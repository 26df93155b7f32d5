"""The statistics behind recommended.json (analysis/numerics.py), on constructed rows."""
import csv
import json
import math
import shutil
from pathlib import Path

import pytest
from scipy.stats import t

from analysis import numerics
from shapes import records


def rows(knob, settings, base, reference, ref_knob=None, seeds=2):
    """One row per (setting, output): settings = {setting: (value, std, wall seconds)} for every
    mechanical output alike, and an energy balance error of 0.001."""
    out = []
    ref_value = settings[reference][0] if reference in settings else None
    for s, (v, sd, wall) in settings.items():
        for o in numerics.OUTPUTS:
            energy = o == "energy_balance_error"
            out.append({"knob": knob, "setting": s, "reference": s == reference, "reference_knob": ref_knob or knob,
                        "base": s == base, "output": o, "value": 0.001 if energy else v,
                        "error": 0.001 if energy else abs(v - ref_value) if ref_value is not None else math.nan,
                        "error_std": 0.0 if energy else sd, "reference_std": 0.0, "wall_seconds": wall,
                        "n_seeds": seeds, "failed": 0})
    return out


def test_pooled_scatter_is_the_root_mean_square_over_settings():
    # two seeds per setting: ddof-1 variance = 2 s^2 (one degree of freedom each)
    r = rows("time_step", {"0.1": (40.0, 0.3, 100), "0.3": (40.1, 0.4, 50)}, "0.3", "0.1")
    sigma, dof = numerics.pooled_scatter(r)["time_step", "peak_friction_deg"]
    assert dof == 2 and sigma == pytest.approx(math.sqrt((2 * 0.09 + 2 * 0.16) / 2))


def test_sample_size_scatter_is_scaled_to_the_reference_size():
    # ddof-0 scatter 1.0 at 100 particles is 0.5 at 400: both pool to 0.5 sqrt(2) (ddof 1) at 400
    r = rows("sample_size", {"100": (40.0, 1.0, 10), "400": (40.0, 0.5, 40)}, "100", "400")
    assert numerics.pooled_scatter(r)["sample_size", "peak_friction_deg"][0] == pytest.approx(0.5 * math.sqrt(2))


def test_noise_is_the_t_interval_of_a_difference_of_means():
    assert numerics.noise(1.0, 3, 2, 2) == pytest.approx(t.ppf(0.975, 3) * 1.0)
    assert numerics.noise(1.0, 10, 4, 4, scale=2.0) == pytest.approx(t.ppf(0.975, 10) * math.sqrt(4 / 4 + 1 / 4))
    assert numerics.seeds_needed(1.0, 0.5) == 32  # 2 sigma sqrt(2/n) <= 0.5


def test_a_cheaper_setting_is_adopted_only_when_within_the_tolerance_itself():
    # scatter 0.05: the cheap setting 0.8 is 0.2 off (within tolerance 0.5 for the friction angles
    # but not for a_c, whose tolerance 0.01 it misses by far): within the noise? no -> not adopted
    settings = {"0.05": (40.0, 0.01, 400), "0.3": (40.0, 0.01, 100), "0.8": (40.2, 0.01, 30)}
    rec = numerics.recommended(rows("time_step", settings, "0.3", "0.05"))["time_step"]
    assert rec["setting"] == "0.3" and rec["base_setting"] == "0.3"
    # the same error with a large scatter: hidden by the scatter, still not adopted (base kept)
    settings = {k: (v, 1.0, w) for k, (v, _, w) in settings.items()}
    rec = numerics.recommended(rows("time_step", settings, "0.3", "0.05"))["time_step"]
    assert rec["setting"] == "0.3" and rec["limited_by_scatter"]
    # an error within every tolerance: the cheaper setting is adopted
    settings = {"0.05": (40.0, 0.001, 400), "0.3": (40.0, 0.001, 100), "0.8": (40.005, 0.001, 30)}
    assert numerics.recommended(rows("time_step", settings, "0.3", "0.05"))["time_step"]["setting"] == "0.8"


def test_a_base_setting_out_of_bounds_gives_way_to_a_dearer_one_within_them():
    settings = {"2e-4": (38.0, 0.01, 400), "5e-4": (38.1, 0.01, 150), "1e-3": (41.0, 0.01, 50)}
    rec = numerics.recommended(rows("loading_rate", settings, "1e-3", "2e-4"))["loading_rate"]
    assert rec["setting"] == "2e-4"  # 5e-4 misses the a_c tolerance (0.1 > 0.01), the reference does not


def test_damping_is_measured_against_the_loading_rate_reference():
    r = rows("loading_rate", {"2e-4": (38.0, 0.5, 400), "1e-3": (38.2, 0.5, 50)}, "1e-3", "2e-4")
    r += rows("damping", {"0.02": (45.0, 0.5, 60), "0.2": (38.2, 0.5, 50)}, "0.2", None, ref_knob="loading_rate")
    for x in r:
        if x["knob"] == "damping" and x["output"] != "energy_balance_error":
            x["error"] = abs(x["value"] - 38.0)
    rec = numerics.recommended(r)["damping"]
    assert rec["setting"] == "0.2" and rec["errors"]["peak_friction_deg"] == pytest.approx(0.2)


def test_a_paired_study_bounds_each_setting_by_its_own_per_seed_differences():
    # four seeds, differences with spread 0.1 (ddof 0): the interval is t(3) 0.1 sqrt(4/3) / 2
    r = rows("time_step", {"0.05": (40.0, 0.0, 400), "0.3": (40.1, 0.1, 100), "0.8": (40.3, 0.1, 30)}, "0.3", "0.05",
             seeds=4)
    for x in r:
        x["paired"] = True
    row = next(x for x in r if x["setting"] == "0.8" and x["output"] == "peak_friction_deg")
    assert numerics.paired_noise(row) == pytest.approx(t.ppf(0.975, 3) * 0.1 * math.sqrt(4 / 3) / 2)
    # 0.8 is 0.3 off on every output: beyond a_c's bound (0.01, or the interval 0.18); the base
    # (0.1 off) is within that interval: kept, flagged as limited by the scatter
    rec = numerics.recommended(r)["time_step"]
    assert rec["setting"] == "0.3" and rec["limited_by_scatter"]
    assert rec["bound"]["a_c_at_peak"] == pytest.approx(t.ppf(0.975, 3) * 0.1 * math.sqrt(4 / 3) / 2)
    assert numerics.seeds_needed(0.1, 0.05, paired=True) == 16 and numerics.seeds_needed(0.1, 0.05) == 32


def test_the_price_at_equal_accuracy_scales_the_shearing_only():
    from studies import cost
    # 2 lines, 100 s of set-up each; ours shears 1000 s in all, the other rule 500 s
    summary = {"full_size_setup_seconds": 100.0, "lines": 2,
               "per_line": {"ours": {"core_seconds": 1200.0}, "other": {"core_seconds": 700.0}}}
    # the rate study adopted a pair (5e-4, 1e-3) for ours; the fastest single rate within the
    # tolerance is 2e-4; the benchmark lines load at 1e-3
    rate = {"reference_inertial": 1e-4, "adopted_rates": [5e-4, 1e-3], "tolerance_deg": 0.5,
            "methods": {"I=0.0002": {"rates": [2e-4], "adopted_if_cheapest": True, "loading_time_over_reference": 0.5},
                        "I=0.001": {"rates": [1e-3], "adopted_if_cheapest": False, "loading_time_over_reference": 0.1},
                        "extrapolated 0.0005,0.001": {"rates": [5e-4, 1e-3], "adopted_if_cheapest": True,
                                                      "loading_time_over_reference": 0.3}}}
    eq = cost.equal_accuracy(summary, rate, base_inertial=1e-3)
    got = eq["wall_hours_on_2_cores"]
    assert got["ours"] == pytest.approx((200 + 1000 * (2 + 1)) / 2 / 3600)
    assert got["other"] == pytest.approx((200 + 500 * 5) / 2 / 3600)
    assert eq["examples_rates"] == [2e-4] and eq["cost_ratio_example_over_ours"]["other"] == pytest.approx(2700 / 3200)


def test_rate_extrapolation_is_exact_on_a_linear_law_and_scored_against_the_slowest_run():
    """phi(I) = phi0 + b I: every pair extrapolates to phi0; the slowest run (I = 1e-4) is itself
    b 1e-4 above phi0, which the scores report as the bias; a curved law fails the tolerance."""
    from analysis import rate
    assert rate.extrapolate(5e-4, 30 + 2000 * 5e-4, 1e-3, 30 + 2000 * 1e-3) == pytest.approx(30.0)
    rates = [1e-4, 2e-4, 5e-4, 1e-3]
    assert set(rate.methods(rates)) == {"I=0.0002", "I=0.0005", "I=0.001", "extrapolated 0.0002,0.0005",
                                        "extrapolated 0.0002,0.001", "extrapolated 0.0005,0.001"}
    cases = [{"shape": s, "seed": k, "inertial": i, "peak_friction_deg": 30 + k * 0.1 + 2000 * i,
              "critical_friction_deg": 25 + 1000 * i, "end_friction_deg": 26 + 1000 * i}
             for s in ("a", "b") for k in (1, 2, 3) for i in rates]
    rows, summary = rate.study(cases)
    m = summary["methods"]["extrapolated 0.0005,0.001"]
    assert m["peak_friction_deg"]["mean_bias"] == pytest.approx(-2000 * 1e-4)  # phi0 - phi(1e-4)
    assert m["critical_friction_deg"]["mean_bias"] == pytest.approx(-0.1)
    assert m["peak_friction_deg"]["sd"] == pytest.approx(0, abs=1e-9) and m["loading_time_over_reference"] == pytest.approx(0.3)
    assert summary["methods"]["I=0.001"]["peak_friction_deg"]["mean_bias"] == pytest.approx(1.8)  # 2000 x 9e-4
    assert not summary["methods"]["I=0.001"]["adopted_if_cheapest"]
    assert summary["methods"]["I=0.0002"]["adopted_if_cheapest"]  # bias 0.2 degrees, loading time 0.5
    assert summary["adopted"] == "extrapolated 0.0005,0.001"  # bias -0.2 degrees for 0.3 of the loading time
    curved = [{**c, "peak_friction_deg": 30 + 200 * math.sqrt(c["inertial"])} for c in cases]
    assert not rate.study(curved)[1]["methods"]["extrapolated 0.0005,0.001"]["adopted_if_cheapest"]


def test_rate_study_counts_critical_bias_only_where_the_critical_state_was_reached():
    """A sample whose runs end short of the critical state (NaN) gives no critical bias: with one
    sample left the interval is infinite and no method is adopted, whatever the peak says."""
    from analysis import rate
    rates = [1e-4, 5e-4, 1e-3]
    cases = [{"shape": "a", "seed": k, "inertial": i, "peak_friction_deg": 30.0 + 0.01 * k,
              "critical_friction_deg": 25.0 if k == 1 else float("nan"), "end_friction_deg": 24.0 + k}
             for k in (1, 2, 3) for i in rates]
    _, summary = rate.study(cases)
    m = summary["methods"]["I=0.001"]
    assert m["peak_friction_deg"]["n"] == 3 and m["peak_friction_deg"]["within_tolerance"]
    assert m["critical_friction_deg"]["n"] == 1 and not m["critical_friction_deg"]["within_tolerance"]
    assert m["end_friction_deg"]["n"] == 3 and summary["adopted"] is None and summary["adopted_rates"] == [1e-4]


def _rate_copies(tmp_path, inertial, porosity_shift=0.0, seeds=(1, 2, 3)):
    """size_2d's committed n = 1600 disc runs, and copies of them as another table's lines at
    ``inertial`` (the same histories: a rate that changes nothing), ``porosity_shift`` added to
    the copies' porosity before loading."""
    src = records.REPO / "results/studies/size_2d/runs"
    for run in (src / f"circular_1600kPa_n1600_seed{k}" for k in seeds):
        copy = tmp_path / "rate" / run.name.replace("_seed", f"_I{inertial:g}_seed")
        shutil.copytree(run, copy)
        for name, key, value in (("params.json", "inertial", inertial), ("summary.json", "porosity0", None)):
            d = json.loads((copy / name).read_text())
            d[key] = value if value is not None else d[key] + porosity_shift
            (copy / name).write_text(json.dumps(d))
    return str(src), str(tmp_path / "rate")


def test_rate_on_collected_runs_pairs_each_seed_with_itself_and_a_rate_that_changes_nothing_has_no_bias(tmp_path):
    from analysis import rate
    series, copies = _rate_copies(tmp_path, 4e-4)
    assert rate.main(["--runs", series, copies, "--particles", "1600", "--out", str(tmp_path / "out")]) == 0
    s = json.loads((tmp_path / "out" / "rate.json").read_text())
    assert s["reference_inertial"] == 2e-4 and s["samples"] == 3 and s["incomplete_samples"] == []
    m = s["methods"]["I=0.0004"]
    for out in ("peak_friction_deg", "critical_friction_deg", "end_friction_deg"):
        assert m[out]["n"] == 3 and m[out]["mean_bias"] == 0.0 and m[out]["ci95_half_width"] == 0.0
    assert s["adopted"] == "I=0.0004"  # the same angles for half the loading time
    cases = list(csv.DictReader(open(tmp_path / "out" / "rate_cases.csv")))
    assert {c["shape"] for c in cases} == {"seed2_circular_1600kPa_n1600"} and len(cases) == 6
    inputs = json.loads((tmp_path / "out" / "provenance.json").read_text())["inputs"]
    assert len(inputs) == 18  # the six runs' params, summaries and histories, not the other sizes'


def test_rate_on_collected_runs_refuses_runs_of_two_prepared_samples_before_writing(tmp_path, capsys):
    from analysis import rate
    series, copies = _rate_copies(tmp_path, 4e-4, porosity_shift=1e-4)
    assert rate.main(["--runs", series, copies, "--out", str(tmp_path / "out")]) == 2
    assert "not one prepared sample" in capsys.readouterr().err and not (tmp_path / "out").exists()
    series, again = _rate_copies(tmp_path / "again", 2e-4)
    assert rate.main(["--runs", series, again, "--out", str(tmp_path / "out")]) == 2
    assert "at I = 0.0002 twice" in capsys.readouterr().err and not (tmp_path / "out").exists()


def test_rate_on_collected_runs_keeps_a_sample_short_of_a_rate_as_incomplete(tmp_path):
    from analysis import rate
    series, copies = _rate_copies(tmp_path, 4e-4, seeds=(1, 2))
    assert rate.main(["--runs", series, copies, "--out", str(tmp_path / "out")]) == 0
    s = json.loads((tmp_path / "out" / "rate.json").read_text())
    # seed 3 has only its 2e-4 run: not scored, but named; the rhombus and the other sizes ran at one rate alone
    assert s["samples"] == 2 and s["incomplete_samples"] == ["seed2_circular_1600kPa_n1600_s3"]
    assert s["methods"]["I=0.0004"]["peak_friction_deg"]["n"] == 2


def test_rate_figure_draws_no_extrapolation_for_a_sample_short_of_the_adopted_pair():
    from analysis import rate
    cases = [{"shape": "discs", "seed": k, "inertial": i, **{o: 20.0 + 1000 * i for o in rate.OUTPUTS}}
             for k in (1, 2) for i in (1e-4, 2e-4, 5e-4) if not (k == 2 and i == 5e-4)]
    fig = rate.figure(cases, {"adopted": "extrapolated 0.0002,0.0005", "adopted_rates": [2e-4, 5e-4]})
    dotted = [ln for ln in fig.axes[0].get_lines() if ln.get_linestyle() == ":"]
    assert len(dotted) == 1 and dotted[0].get_ydata()[0] == pytest.approx(20.0)  # seed 1's line to I = 0


def test_rate_on_collected_runs_refuses_a_run_that_did_not_record_its_rate(tmp_path, capsys):
    from analysis import rate
    series, copies = _rate_copies(tmp_path, 4e-4)
    run = next(Path(copies).iterdir())
    params = json.loads((run / "params.json").read_text())
    del params["inertial"]
    (run / "params.json").write_text(json.dumps(params))
    assert rate.main(["--runs", series, copies, "--out", str(tmp_path / "out")]) == 2
    assert "no inertial number" in capsys.readouterr().err and not (tmp_path / "out").exists()


def test_rate_on_collected_runs_scores_only_the_rates_asked(tmp_path):
    from analysis import rate
    series, copies = _rate_copies(tmp_path, 4e-4)
    _, slower = _rate_copies(tmp_path / "slow", 1e-4, seeds=(1,))  # a third rate on one seed only
    args = ["--runs", series, copies, slower, "--particles", "1600", "--out", str(tmp_path / "out")]
    assert rate.main(args) == 0
    assert json.loads((tmp_path / "out" / "rate.json").read_text())["samples"] == 1  # against 1e-4: seed 1 alone
    assert rate.main(args + ["--rates", "2e-4", "4e-4"]) == 0
    s = json.loads((tmp_path / "out" / "rate.json").read_text())
    assert s["reference_inertial"] == 2e-4 and s["samples"] == 3 and set(s["methods"]) == {"I=0.0004"}
