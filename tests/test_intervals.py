"""The seed intervals (analysis/intervals.py) against closed forms."""
import math

import numpy as np
import pytest

from analysis import intervals


def test_t_quantiles_of_the_tables():
    assert intervals.t_quantile(2) == pytest.approx(4.303, abs=5e-4)  # t(0.975, 2)
    assert intervals.t_quantile(1) == pytest.approx(12.706, abs=5e-4)
    assert intervals.t_quantile(10, level=0.90) == pytest.approx(1.812, abs=5e-4)  # t(0.95, 10)
    assert intervals.t_quantile(0) == math.inf


def test_mean_interval_of_three_seeds_in_closed_form():
    ci = intervals.mean_interval([1.0, 2.0, 3.0, np.nan])  # the NaN is left out: n = 3, sd = 1
    assert ci["n"] == 3 and ci["mean"] == pytest.approx(2.0) and ci["sd"] == pytest.approx(1.0)
    assert ci["half_width"] == pytest.approx(4.303 / math.sqrt(3), abs=5e-4)
    assert ci["low"] == pytest.approx(2.0 - ci["half_width"]) and ci["high"] == pytest.approx(2.0 + ci["half_width"])


def test_one_seed_has_no_interval():
    ci = intervals.mean_interval([5.0])
    assert ci["mean"] == 5.0 and math.isnan(ci["sd"]) and ci["half_width"] == math.inf


def test_paired_difference_removes_the_shared_scatter():
    sample = np.array([30.0, 34.0, 28.0, 31.0])  # large seed-to-seed scatter, shared by both settings
    d = np.array([0.2, 0.4, 0.3, 0.1])
    ci = intervals.paired_difference(sample + d, sample)
    assert ci["mean"] == pytest.approx(0.25) and ci["sd"] == pytest.approx(np.std(d, ddof=1))
    assert ci["half_width"] == pytest.approx(intervals.t_quantile(3) * np.std(d, ddof=1) / 2)  # sqrt(4) = 2
    with pytest.raises(ValueError):
        intervals.paired_difference([1, 2], [1, 2, 3])


def test_half_width_with_pooled_degrees_of_freedom():
    assert intervals.half_width(2.0, 4, dof=10) == pytest.approx(2.228 * 2.0 / 2, abs=5e-4)  # t(0.975, 10) = 2.228


def test_a_table_number_has_its_decimals_and_a_dash_when_missing():
    assert intervals.number(23.6449) == "23.64"
    assert intervals.number(-0.2712, 3) == "-0.271"
    assert intervals.number(None) == intervals.number(float("nan")) == intervals.number(float("inf")) == "-"


def test_welch_half_width_closed_form_and_limits():
    """sds 1 and 2 over three values each: variances of the means 1/3 and 4/3, Welch's dof
    (5/3) ** 2 / ((1/9 + 16/9) / 2) = 50/17; both variances 0 gives 0, a non-finite one infinity."""
    from analysis import intervals as iv
    assert iv.welch_half_width(1 / 3, 3, 4 / 3, 3) == pytest.approx(iv.t_quantile(50 / 17) * (5 / 3) ** 0.5, rel=1e-12)
    assert iv.welch_half_width(0.0, 3, 0.0, 4) == 0.0
    assert iv.welch_half_width(float("inf"), 1, 0.5, 3) == float("inf")


def test_prediction_interval_of_three_seeds_in_closed_form():
    # 1, 2, 3: mean 2, sd 1, t(0.975, 2) = 4.303; one more value: 2 +- 4.303 * sqrt(1 + 1/3)
    p = intervals.prediction_interval([1.0, 2.0, 3.0])
    assert p["mean"] == pytest.approx(2.0) and p["sd"] == pytest.approx(1.0) and p["n"] == 3
    assert p["half_width"] == pytest.approx(4.303 * math.sqrt(4 / 3), abs=1e-3)
    assert (p["low"], p["high"]) == pytest.approx((2 - p["half_width"], 2 + p["half_width"]))
    assert math.isinf(intervals.prediction_interval([5.0])["half_width"])
