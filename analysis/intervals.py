"""Means over seeds and their confidence intervals: the one home of the Student-t interval.

A study repeats a case over independent seeds (prepared samples); its result is the mean over the
seeds with a 95 % confidence interval from Student's t distribution,

    mean +- t(1 - (1 - level) / 2, n - 1) * sd / sqrt(n),

with ``sd`` the sample standard deviation (ddof 1) of the n seed values. A paired comparison (two
settings run on the same prepared sample of each seed) is the same interval on the per-seed
differences, so that the sample-to-sample scatter cancels. The interval assumes the seed values
(or their differences) are independent and roughly normal; with n < 2 it is undefined (infinite).
Every summary that reports an interval over seeds calls these functions
(:mod:`analysis.rate`, :mod:`analysis.numerics`). Pure numpy/scipy.
"""
from __future__ import annotations

import math

import numpy as np
from scipy import stats

__all__ = ["t_quantile", "half_width", "mean_interval", "prediction_interval", "paired_difference", "pm", "number"]


def t_quantile(dof: float, level: float = 0.95) -> float:
    """Two-sided Student-t quantile: the t with P(|T| <= t) = ``level`` for ``dof`` degrees of freedom.

    Parameters
    ----------
    dof : float
        Degrees of freedom (> 0).
    level : float
        Confidence level in (0, 1) (0.95: the 0.975 quantile; t(0.975, 2) = 4.303).

    Returns
    -------
    float
        The quantile (dimensionless); infinite when ``dof`` is not positive.
    """
    if not 0 < level < 1:
        raise ValueError(f"level {level} is not in (0, 1)")
    if not dof > 0:
        return math.inf
    return float(stats.t.ppf(1 - (1 - level) / 2, dof))


def welch_half_width(var_a: float, n_a: int, var_b: float, n_b: int, level: float = 0.95) -> float:
    """Half-width of the interval of a difference of two independent means (Welch-Satterthwaite).

    Parameters
    ----------
    var_a, var_b : float
        The variances of the two means (sd ** 2 / n), in the values' unit squared.
    n_a, n_b : int
        How many values each mean is of (two or more for a finite interval).
    level : float
        Confidence level.

    Returns
    -------
    float
        t(level, Welch's dof) x sqrt(var_a + var_b); 0 when both variances are 0, infinite when
        either is not finite.
    """
    var = var_a + var_b
    if not math.isfinite(var):
        return math.inf
    if var == 0:
        return 0.0
    dof = var ** 2 / (var_a ** 2 / (n_a - 1) + var_b ** 2 / (n_b - 1))
    return t_quantile(dof, level) * math.sqrt(var)


def half_width(sd: float, n: int, level: float = 0.95, dof: float | None = None) -> float:
    """Half-width of the t-interval of a mean of ``n`` values with standard deviation ``sd``.

    Parameters
    ----------
    sd : float
        Sample standard deviation (ddof 1) of the values, in their unit.
    n : int
        Number of values.
    level : float
        Confidence level.
    dof : float, optional
        Degrees of freedom of ``sd`` when it was pooled from elsewhere; default n - 1.

    Returns
    -------
    float
        ``t_quantile(dof, level) * sd / sqrt(n)`` in the values' unit; infinite when n < 2 (and no
        ``dof`` given) or ``sd`` is not finite.
    """
    dof = n - 1 if dof is None else dof
    if n < 1 or not dof > 0 or not math.isfinite(sd):
        return math.inf
    return t_quantile(dof, level) * sd / math.sqrt(n)


def mean_interval(values, level: float = 0.95) -> dict:
    """Mean, standard deviation and t-interval of a set of seed values (non-finite ones left out).

    Parameters
    ----------
    values : (n,) array_like
        One value per seed, any unit.
    level : float
        Confidence level (default 95 %).

    Returns
    -------
    dict
        ``mean``, ``sd`` (ddof 1; NaN when n < 2), ``n`` (finite values used), ``half_width``
        (infinite when n < 2), ``low`` and ``high`` (mean -+ half_width) and ``level``; all in the
        values' unit. With no finite value the mean is NaN.
    """
    v = np.asarray(values, float).ravel()
    v = v[np.isfinite(v)]
    n = int(v.size)
    mean = float(np.mean(v)) if n else math.nan
    sd = float(np.std(v, ddof=1)) if n > 1 else math.nan
    h = half_width(sd, n, level) if n > 1 else math.inf
    return {"mean": mean, "sd": sd, "n": n, "half_width": h, "low": mean - h, "high": mean + h, "level": level}


def prediction_interval(values, level: float = 0.95) -> dict:
    """The range one more independent seed's value falls in at ``level``, from ``n`` seed values:
    mean +- t(level, n - 1) * sd * sqrt(1 + 1/n). It judges a single run of another case (one
    seed has no interval of its own) against a cell's seeds.

    Parameters
    ----------
    values : (n,) array_like
        One value per seed, any unit (non-finite ones left out).
    level : float
        Confidence level (default 95 %).

    Returns
    -------
    dict
        :func:`mean_interval`'s keys, with ``half_width``, ``low`` and ``high`` those of the
        prediction (infinite when n < 2), in the values' unit.
    """
    out = mean_interval(values, level)
    out["half_width"] = out["half_width"] * math.sqrt(out["n"] + 1)  # t sd / sqrt(n) -> t sd sqrt(1 + 1/n)
    out["low"], out["high"] = out["mean"] - out["half_width"], out["mean"] + out["half_width"]
    return out


def paired_difference(a, b, level: float = 0.95) -> dict:
    """The t-interval of the mean per-seed difference ``a - b`` of two paired sets of seed values.

    Parameters
    ----------
    a, b : (n,) array_like
        The two settings' values, seed by seed in the same order (a pair with a non-finite value is
        left out).
    level : float
        Confidence level.

    Returns
    -------
    dict
        :func:`mean_interval` of the differences ``a - b`` (same keys, the values' unit).

    Raises
    ------
    ValueError
        ``a`` and ``b`` of different lengths.
    """
    a, b = np.asarray(a, float).ravel(), np.asarray(b, float).ravel()
    if a.shape != b.shape:
        raise ValueError(f"paired values of different lengths: {a.size} and {b.size}")
    return mean_interval(a - b, level)


def pm(mean: float, half_width: float, digits: int = 1, signed: bool = False) -> str:
    """A value and its half-width as the study tables write them: ``m +- h`` (``digits`` decimals;
    ``signed``: the value with its sign, as a difference or bias), ``m`` alone when the half-width
    is not finite (one run), ``-`` when the value is not."""
    if not math.isfinite(mean):
        return "-"
    m = f"{mean:{'+' if signed else ''}.{digits}f}"
    return f"{m} +- {half_width:.{digits}f}" if math.isfinite(half_width) else m


def number(v, digits: int = 2) -> str:
    """A table cell's number with ``digits`` decimals, ``-`` when it is missing (None) or not finite."""
    return "-" if v is None or (isinstance(v, float) and not math.isfinite(v)) else f"{v:.{digits}f}"
