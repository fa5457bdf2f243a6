"""The error of a correlated mean (analysis.fields.correlation): on AR(1) series of the
lengths a bracket window has, the stated one-σ error covers the true mean in 68 ± 5 % of
1,000 draws, where σ/√n (no correlation) covers far less."""

import numpy as np
import pytest

from analysis.fields.correlation import ar1_inefficiency, correlated_mean


def ar1(rng, a, n, burn=300):
    """An AR(1) series x_i = a x_{i-1} + e_i (unit innovations; true mean 0)."""
    e = rng.normal(size=n + burn)
    x = np.zeros(n + burn)
    for i in range(1, n + burn):
        x[i] = a * x[i - 1] + e[i]
    return x[burn:]


@pytest.mark.parametrize("a", [0.5, 0.8, 0.9])
@pytest.mark.parametrize("n", [100, 250])
def test_the_stated_error_covers_the_true_mean_in_68_percent_of_draws(a, n):
    rng = np.random.default_rng(int(100 * a) + n)
    covered = naive = 0
    for _ in range(1000):
        x = ar1(rng, a, n)
        result = correlated_mean(x)
        covered += abs(result.mean) <= result.error
        naive += abs(x.mean()) <= x.std(ddof=1) / np.sqrt(n)
    assert 0.63 <= covered / 1000 <= 0.73, covered / 1000
    assert naive / 1000 < 0.55  # ignoring the correlation understates the error


def test_the_inefficiency_of_a_long_ar1_series_is_the_analytic_one():
    rng = np.random.default_rng(5)
    for a in (0.5, 0.8):
        g = ar1_inefficiency(ar1(rng, a, 20000) - 0.0)
        assert abs(g - (1 + a) / (1 - a)) < 0.1 * (1 + a) / (1 - a)


def test_a_drift_is_not_mistaken_for_correlation_with_detrend():
    rng = np.random.default_rng(7)
    x = 0.05 * np.arange(200) + rng.normal(size=200)
    assert correlated_mean(x, detrend=True).statistical_inefficiency < 1.6
    assert correlated_mean(x).statistical_inefficiency > 5  # the drift looks correlated
