"""Peak, critical state and dilation from constructed histories with known answers."""
import math

import numpy as np
import pytest

from analysis import strength


def constructed_biaxial(n=301, end=0.3):
    """sin phi rises to 0.5 at eps1 = 0.05, decays to 0.4 by 0.15 and stays; eps_v contracts,
    then dilates at d eps_v / d eps1 = -0.5 until 0.12, then stays constant."""
    e1 = np.linspace(0, end, n)
    m = np.where(e1 < 0.05, 0.5 * e1 / 0.05, np.where(e1 < 0.15, 0.5 - 0.1 * (e1 - 0.05) / 0.1, 0.4))
    ev = np.where(e1 < 0.02, 0.2 * e1, 0.004 - 0.5 * (np.minimum(e1, 0.12) - 0.02))
    return e1, m, ev


def test_biaxial_summary_of_a_constructed_history():
    e1, m, ev = constructed_biaxial()
    s = strength.summarise(e1, m, ev, "biaxial", span=0.05)  # the mechanism at a 5 % window
    assert s["peak_friction_deg"] == pytest.approx(30.0)  # asin(0.5)
    assert s["peak_at"] == pytest.approx(0.05)
    assert s["critical_reached"] and s["critical_reason"] == "reached"
    # the window reaches back into the decay only as far as a 5 % window's slope stays below 0.1
    assert s["critical_friction_deg"] == pytest.approx(math.degrees(math.asin(0.4)), abs=0.05)
    assert 0.13 < s["critical_window"][0] < 0.16 and s["critical_window"][1] == pytest.approx(0.3)
    assert s["critical_volume"] == pytest.approx(0.004 - 0.05, abs=1e-6)  # constant after 0.12
    assert s["end_window"] == pytest.approx([0.25, 0.3]) and s["end_ratio"] == pytest.approx(0.4)
    assert s["ratio_slope"] == pytest.approx(0, abs=1e-9) and s["volume_slope"] == pytest.approx(0, abs=1e-9)
    assert s["dilation_deg"] == pytest.approx(math.degrees(math.asin(0.5 / 2.5)), abs=1e-9)  # d / (2 + d), d = 0.5
    assert 0.02 < s["dilation_at"] < 0.12


def test_a_biaxial_test_still_dilating_at_its_end_has_no_critical_values():
    e1 = np.linspace(0, 0.4, 401)
    m = 0.45 - 0.05 * np.exp(-e1 / 0.05)  # the ratio has flattened (slope 1e-3 at the end)...
    ev = -0.1 * e1  # ...but the sample still dilates at 0.1 > 0.0355 (psi = 2.7 degrees)
    s = strength.summarise(e1, m, ev, "biaxial", span=0.05)
    assert not s["critical_reached"] and "d volume/dx| = 0.1 " in s["critical_reason"]
    assert math.isnan(s["critical_friction_deg"]) and math.isnan(s["critical_ratio"])
    assert all(math.isnan(v) for v in s["critical_window"])
    assert s["end_window"] == pytest.approx([0.35, 0.4]) and s["volume_slope"] == pytest.approx(-0.1)
    assert s["end_friction_deg"] == pytest.approx(math.degrees(math.asin(np.mean(m[350:]))))


def test_a_test_shorter_than_the_window_and_one_that_flattens_too_late():
    e1, m, ev = constructed_biaxial(n=41, end=0.04)
    s = strength.summarise(e1, m, ev, "biaxial", span=0.05)
    assert not s["critical_reached"] and "less than the window" in s["critical_reason"]
    e1, m, ev = constructed_biaxial(n=191, end=0.19)  # the default window, 20 %, is longer than the test
    assert "less than the window 0.2" in strength.summarise(e1, m, ev, "biaxial")["critical_reason"]
    e1 = np.linspace(0, 0.3, 301)
    s = strength.summarise(e1, np.minimum(e1, 0.27), 0 * e1, "biaxial", span=0.05)  # flat only over the last 0.03
    assert not s["critical_reached"] and "d ratio/dx| = 0.355 " in s["critical_reason"]  # the ramp over 0.25-0.27


def test_the_thresholds_are_parameters():
    e1 = np.linspace(0, 0.4, 401)
    s = strength.summarise(e1, 0.4 + 0.05 * e1, 0 * e1, "biaxial")  # slope 0.05 < 0.1: reached
    assert s["critical_reached"] and s["critical_criterion"] == {"span": 0.2, "ratio_rate": 0.1,
                                                                 "volume_rate": pytest.approx(0.035525, abs=1e-6)}
    assert not strength.summarise(e1, 0.4 + 0.05 * e1, 0 * e1, "biaxial", ratio_rate=0.04)["critical_reached"]
    assert not strength.summarise(e1, 0.4 + 0 * e1, 0 * e1, "biaxial", span=0.5)["critical_reached"]


def test_the_default_window_is_the_kinds():
    """Biaxial 20 % of axial strain, direct shear 5 % of the box length; a run's params.json gives
    its own (criterion_of), and a run without one is judged by its kind's default."""
    assert strength.CRITICAL_SPAN == {"biaxial": 0.2, "shear": 0.05}
    x = np.linspace(0, 0.4, 401)
    for kind in ("biaxial", "shear"):
        c = strength.critical_state(x, 0.4 + 0 * x, 0 * x, kind)
        assert c["critical_criterion"]["span"] == strength.CRITICAL_SPAN[kind]
        assert c["end_window"] == pytest.approx([0.4 - strength.CRITICAL_SPAN[kind], 0.4])
        assert strength.criterion_of({}, kind)["span"] == strength.CRITICAL_SPAN[kind]
    assert strength.criterion_of({"critical_span": 0.05}, "biaxial")["span"] == 0.05


def test_direct_shear_summary_and_an_unfinished_test():
    x = np.linspace(0, 0.15, 151)
    ratio = np.minimum(0.8, 0.8 * x / 0.03)
    dil = 0.25 * x  # still dilating: no critical state
    s = strength.summarise(x, ratio, dil, "shear")
    assert s["peak_friction_deg"] == pytest.approx(math.degrees(math.atan(0.8)))
    assert s["dilation_deg"] == pytest.approx(math.degrees(math.atan(0.25)))
    assert not s["critical_reached"] and s["end_window"][1] == pytest.approx(0.15)
    assert math.isnan(s["critical_friction_deg"]) and s["end_friction_deg"] == pytest.approx(math.degrees(math.atan(0.8)))
    dil = np.minimum(0.25 * x, 0.01)  # stops dilating at x = 0.04: critical from there
    s = strength.summarise(x, ratio, dil, "shear")
    assert s["critical_reached"] and s["critical_friction_deg"] == pytest.approx(math.degrees(math.atan(0.8)))
    assert 0.03 < s["critical_window"][0] < 0.045  # from about where the dilation stops


def test_dilatancy_formula_and_its_inverse():
    # plane strain: d eps_1 = 1, d eps_3 = -1.5 (lateral extension), d eps_v = -0.5: sin psi = 0.5 / 2.5
    assert strength.dilatancy_deg(-0.5, "biaxial") == pytest.approx(math.degrees(math.asin(0.5 / (1 + 1.5))))
    assert strength.dilatancy_deg(0.0, "biaxial") == 0.0 and strength.dilatancy_deg(0.2, "biaxial") < 0  # contraction
    assert strength.dilatancy_deg(math.tan(math.radians(7)), "shear") == pytest.approx(7.0)
    for kind in ("biaxial", "shear"):
        r = strength.volume_rate_of(3.0, kind)
        assert strength.dilatancy_deg(-r if kind == "biaxial" else r, kind) == pytest.approx(3.0)


def test_window_slopes_are_exact_on_lines_and_windows_end_at_each_point():
    x = np.linspace(0, 1, 21)
    slopes, start = strength.window_slopes(x, 3 * x - 1, span=0.2)
    assert np.isnan(slopes[:4]).all() and np.allclose(slopes[4:], 3.0)  # x[4] = 0.2 is the first full window
    assert start[-1] == 16 and start[4] == 0
    slopes, start = strength.window_slopes(x, x ** 2, width=3)
    assert slopes[2] == pytest.approx(2 * x[1]) and start[2] == 0  # a centred chord of a parabola


def test_sliding_slopes_are_exact_on_lines():
    x = np.linspace(0, 1, 20)
    np.testing.assert_allclose(strength.sliding_slopes(x, 3 * x - 1, 5), 3.0)
    assert len(strength.sliding_slopes(x, x, 5)) == 16


def test_critical_window_keeps_its_index_form():
    e1, m, ev = constructed_biaxial()
    a, b, reached = strength.critical_window(e1, m, ev, span=0.05)
    assert reached and b == len(e1) and 130 < a < 160
    a, b, reached = strength.critical_window(e1, m, ev, rate=1e-9, width=30)  # only an exactly flat end holds: this one
    assert reached and b == len(e1)


def test_slope_noise_of_constructed_histories():
    """A level history has no slope scatter and every window below the thresholds; a steady ramp
    has no scatter either and no window below; noise on a level history scatters the slopes."""
    from analysis import strength
    x = np.linspace(0, 0.4, 401)
    level = {"x": x, "stress_ratio": np.full_like(x, 0.4), "eps_v": np.zeros_like(x)}
    s = strength.slope_noise(level, "biaxial", span=0.05)
    assert s["windows"] == int(np.sum(x[:-50] >= 0.15 - 1e-12)) and s["ratio_slope_sd"] == pytest.approx(0, abs=1e-9)
    assert s["share_below"] == 1.0
    ramp = dict(level, stress_ratio=0.4 + 0.5 * x)
    r = strength.slope_noise(ramp, "biaxial", span=0.05)
    assert r["ratio_slope_sd"] == pytest.approx(0, abs=1e-9) and r["share_below"] == 0.0
    noisy = dict(level, stress_ratio=0.4 + 0.03 * np.random.default_rng(1).standard_normal(x.size))
    n = strength.slope_noise(noisy, "biaxial", span=0.05)
    # white noise of sd 0.03 on 51 points 0.001 apart: slope sd = 0.03 / sqrt(sum (x - xbar)^2) = 0.28
    assert n["ratio_slope_sd"] == pytest.approx(0.03 / np.sqrt(np.sum((x[:51] - x[:51].mean()) ** 2)), rel=0.25)


def test_a_summary_judged_again_under_the_current_criterion(tmp_path):
    """A run stopped at 20 % under the old 5 % window reached the critical state then; judged again
    under the 20 % default it has not (its 20 % window reaches back into the peak), and the
    loading's criterion is kept beside the new one. scripts/analyze --rejudge rewrites the
    summary.json the headline reads, and runs.criterion then gives the new criterion."""
    import json
    from analysis import analyze, runs
    e1, m, ev = constructed_biaxial(n=201, end=0.2)
    old = {"status": "done", **strength.summarise(e1, m, ev, "biaxial", span=0.05)}
    assert old["critical_reached"]
    new = strength.rejudged(old, {"x": e1, "stress_ratio": m, "eps_v": ev}, "biaxial")
    assert not new["critical_reached"] and math.isnan(new["critical_friction_deg"])
    assert new["critical_criterion"]["span"] == 0.2 and new["critical_criterion_loaded"]["span"] == 0.05
    assert new["end_window"] == pytest.approx([0.0, 0.2]) and new["status"] == "done" and old["critical_reached"]
    again = strength.rejudged(new, {"x": e1, "stress_ratio": m, "eps_v": ev}, "biaxial", span=0.1)
    assert again["critical_criterion_loaded"]["span"] == 0.05  # the loading's, not the last judgement's
    # the file form, as the analysis reads it
    (tmp_path / "params.json").write_text(json.dumps({"kind": "biaxial", "critical_span": 0.05}))
    (tmp_path / "summary.json").write_text(json.dumps(old))
    (tmp_path / "history.csv").write_text("x,stress_ratio,eps_v\n" + "".join(f"{a!r},{b!r},{c!r}\n" for a, b, c in zip(e1, m, ev)))
    assert runs.criterion(runs.load(tmp_path))["span"] == 0.05
    analyze.rejudge(tmp_path)
    run = runs.load(tmp_path)
    assert not run["summary"]["critical_reached"] and runs.criterion(run)["span"] == 0.2
    (tmp_path / "summary.json").write_text(json.dumps({**old, "status": "interrupted at x = 0.1"}))
    with pytest.raises(runs.RunError, match="interrupted"):
        analyze.rejudge(tmp_path)
