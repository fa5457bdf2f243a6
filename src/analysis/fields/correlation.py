"""The standard error of the mean of a correlated series: equilibration segments, blocks.

Successive equilibration segments of a mixture are correlated (the statistical inefficiency
of the reference's Δy series is about 5-9 segments), so σ/√n understates the error of a
window mean by a factor √g.  For a series x_1..x_n the error of its mean is

    ε = t_0.8413(ν) · s · sqrt(g_n / n) / sqrt(1 − g_n / n),    ν = n / g_n − 1,

with s the sample standard deviation and g_n the statistical inefficiency of n samples.
g_n is that of an AR(1) process fitted to the series: the lag-1 autocorrelation r₁ of the
residuals (about the mean, or about a fitted line with ``detrend``), corrected for its
small-sample bias (Kendall 1954: a ≈ r₁ + (1 + 3 r₁)/n), and the exact finite-n inefficiency

    g_n = (1 + a)/(1 − a) − 2a(1 − aⁿ) / (n (1 − a)²).

The factor 1/sqrt(1 − g_n/n) undoes the bias of s² (it is measured about the series' own
mean), and Student's t with the effective number of samples makes the interval a 68 %
one when that number is small.  On AR(1) series (a = 0.5, 0.8, 0.9; 100-250 samples)
the stated error covers the true mean in 66-71 % of 1,000 draws (tests/test_correlation.py).

pymbar's integrated estimate (:func:`pymbar.timeseries.statistical_inefficiency`, sample
autocorrelation summed to its first zero) is reported beside it (``g_pymbar``) and the
larger of the two is used: on the same short AR(1) series it alone covers the mean in only
56-70 % (a = 0.9, 100 samples: 56 %), because a noisy sample autocorrelation is cut off early
(pymbar warns that it "may be an underestimate" when the timescales are long).
"""

from __future__ import annotations

import contextlib
import io
import math
from dataclasses import dataclass

import numpy as np
from scipy import stats

#: one standard error: the 84.13 % quantile (a two-sided 68.27 % interval)
ONE_SIGMA_QUANTILE = stats.norm.cdf(1.0)
#: the largest AR(1) coefficient fitted (a near 1: a series far too short for its timescale)
MAX_CORRELATION = 0.98


@dataclass(frozen=True)
class CorrelatedMean:
    """Mean of a series and its error accounting for the correlation of its samples."""

    mean: float
    error: float
    statistical_inefficiency: float
    g_ar1: float
    g_pymbar: float
    effective_samples: float
    n: int


def _pymbar_inefficiency(residuals: np.ndarray) -> float:
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        from pymbar import timeseries  # noqa: PLC0415 - prints a banner when imported

        return float(timeseries.statistical_inefficiency(residuals, fast=False))


def ar1_finite_inefficiency(a: float, n: float) -> float:
    """g_n = (1 + a)/(1 − a) − 2a(1 − aⁿ)/(n (1 − a)²): the inefficiency of a mean of n
    successive samples of an AR(1) process of coefficient a (see the module)."""
    return (1.0 + a) / (1.0 - a) - 2.0 * a * (1.0 - a**n) / (n * (1.0 - a) ** 2)


def ar1_inefficiency(residuals: np.ndarray) -> float:
    """g_n of the bias-corrected AR(1) fit to ``residuals`` (see the module)."""
    r = np.asarray(residuals, dtype=float)
    n = r.size
    denominator = float(np.dot(r, r))
    if n < 3 or denominator == 0.0:
        return 1.0
    r1 = float(np.dot(r[1:], r[:-1])) / denominator
    a = min(r1 + (1.0 + 3.0 * r1) / n, MAX_CORRELATION)
    if a <= 0.0:
        return 1.0
    return ar1_finite_inefficiency(a, n)


def correlated_mean(series, detrend: bool = False) -> CorrelatedMean:
    """The mean of ``series`` and its one-σ error (see the module); with ``detrend`` the
    inefficiency is measured on the residuals about a fitted straight line (a window that
    may still drift), the spread too.

    Examples
    --------
    White noise has g ≈ 1; an AR(1) series with a = 0.8 about 9 (= (1 + a)/(1 − a)):

    >>> import numpy as np
    >>> rng = np.random.default_rng(0)
    >>> round(correlated_mean(rng.normal(size=2000)).statistical_inefficiency, 1)
    1.0
    >>> x = np.zeros(5000)
    >>> for i in range(1, x.size):
    ...     x[i] = 0.8 * x[i - 1] + rng.normal()
    >>> 7 < correlated_mean(x).statistical_inefficiency < 11
    True
    """
    x = np.asarray(series, dtype=float)
    x = x[np.isfinite(x)]
    n = x.size
    if n < 3:
        return CorrelatedMean(float(np.mean(x)) if n else math.nan, math.inf, math.nan,
                              math.nan, math.nan, float(n), n)
    t = np.arange(n)
    residuals = x - (np.polyval(np.polyfit(t, x, 1), t) if detrend else x.mean())
    g_ar1 = ar1_inefficiency(residuals)
    g_pymbar = _pymbar_inefficiency(residuals) if np.ptp(residuals) > 0 else 1.0
    g = min(max(g_ar1, g_pymbar, 1.0), n / 2.0)
    spread = math.sqrt(float(np.dot(residuals, residuals)) / (n - (2 if detrend else 1)))
    effective = n / g
    quantile = float(stats.t.ppf(ONE_SIGMA_QUANTILE, max(effective - 1.0, 1.0)))
    error = quantile * spread * math.sqrt(g / n) / math.sqrt(1.0 - g / n)
    return CorrelatedMean(float(x.mean()), error, g, g_ar1, g_pymbar, effective, n)


#: segments over which a bracket estimates the inefficiency of its Δy series (the issue's
#: "over ≥ 50 segments": the last 100, or all of them while fewer)
INEFFICIENCY_SPAN = 100
#: fewer segments than this: no estimate (NaN), the window errors stay uncorrected
INEFFICIENCY_MINIMUM = 10


def pooled_inefficiency(series_list, span: int = INEFFICIENCY_SPAN,
                        minimum: int = INEFFICIENCY_MINIMUM) -> float:
    """The larger statistical inefficiency of the last ``span`` entries of each series
    (residuals about a fitted line: a slow drift is not correlation), NaN while the
    shortest has fewer than ``minimum``."""
    series = [np.asarray(s, dtype=float)[-span:] for s in series_list]
    if not series or min(s.size for s in series) < minimum:
        return math.nan
    return max(correlated_mean(s, detrend=True).statistical_inefficiency for s in series)
