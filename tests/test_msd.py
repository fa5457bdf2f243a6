"""MSD by starting bin (fig 7) against a naive loop and an analytic random walk."""

import numpy as np
import pytest

from analysis.fields.msd import (
    MIN_STRAIN_WINDOW_LAGS,
    MSDByStartingBin,
    diffusivity_from_msd,
    diffusivity_in_strain_window,
)


def naive_msd(traj, edges, max_lag, origin_every, groups, n_groups):
    n_bins = len(edges) - 1
    sums = np.zeros((n_groups, max_lag + 1, n_bins))
    counts = np.zeros_like(sums)
    for t0 in range(0, len(traj) - max_lag, origin_every):
        for i in range(traj.shape[1]):
            k = np.digitize(traj[t0, i], edges) - 1
            if not 0 <= k < n_bins:
                continue
            for lag in range(max_lag + 1):
                sums[groups[i], lag, k] += (traj[t0 + lag, i] - traj[t0, i]) ** 2
                counts[groups[i], lag, k] += 1
    return sums / np.maximum(counts, 1), counts


def test_streaming_msd_matches_naive_loop():
    rng = np.random.default_rng(0)
    traj = np.cumsum(rng.normal(0, 0.2, size=(40, 30)), axis=0) + rng.uniform(0, 4, 30)
    edges = np.arange(0.0, 5.0)
    groups = rng.integers(0, 2, 30)
    acc = MSDByStartingBin(edges, max_lag=5, origin_every=3, n_blocks=1, groups=groups,
                           n_groups=2)
    for t in range(len(traj)):
        acc.add_sample(traj[t], block=0 if t < len(traj) - 5 else None)
    reference, counts = naive_msd(traj, edges, 5, 3, groups, 2)
    fast = acc.msd()[0]
    ok = counts > 0
    np.testing.assert_allclose(fast[ok], reference[ok], rtol=1e-12)
    np.testing.assert_array_equal(acc.count[0], counts)


def test_random_walk_diffusivity_is_recovered():
    rng = np.random.default_rng(1)
    diffusivity, dt = 0.02, 0.1
    n_atoms, n_steps = 4000, 60
    steps = rng.normal(0, np.sqrt(2 * diffusivity * dt), size=(n_steps, n_atoms))
    traj = 5.0 + np.cumsum(steps, axis=0)
    acc = MSDByStartingBin(np.array([0.0, 5.0, 10.0]), max_lag=20, origin_every=5,
                           n_blocks=1)
    for t in range(n_steps):
        acc.add_sample(traj[t], block=0)
    lag_times = np.arange(21) * dt
    d = diffusivity_from_msd(lag_times, acc.msd()[0, 0], fit_start=0.3)
    assert d[0] == pytest.approx(diffusivity, rel=0.05)
    assert d[1] == pytest.approx(diffusivity, rel=0.05)


def test_ballistic_offset_does_not_bias_slope():
    lag = np.linspace(0, 3, 31)
    msd = np.where(lag < 0.2, 4 * lag**2, 0.16 + 0.08 * (lag - 0.2))  # ballistic then diffusive
    assert diffusivity_from_msd(lag, msd[:, None], fit_start=0.5)[0] == pytest.approx(0.04)
    with pytest.raises(ValueError):
        diffusivity_from_msd(lag, msd[:, None], fit_start=5.0)


# ----------------------------------------------------------------------------- strain window
def caged_msd(lag, shear_rate, b=0.04, escape_strain=0.3, plateau=0.05):
    """Analytic MSD of a sheared dense flow: a cage plateau until the strain γ̇τ reaches
    ``escape_strain``, then diffusive with D = b γ̇ (slope 2D)."""
    return plateau + 2 * b * shear_rate * np.maximum(lag - escape_strain / shear_rate, 0.0)


def test_strain_window_matches_a_naive_per_bin_fit():
    rng = np.random.default_rng(3)
    lag = np.arange(41) * 0.1
    rates = np.array([0.0, 0.08, 0.2, 0.5, 1.1, np.nan])
    msd = rng.random((3, 2, lag.size, rates.size)).cumsum(axis=2)
    fast = diffusivity_in_strain_window(lag, msd, rates, 0.5, 1.5)
    for j, rate in enumerate(rates):
        use = (lag >= 0.5 / rate) & (lag <= 1.5 / rate + 1e-9) if np.isfinite(rate) and rate > 0 else lag < 0
        for block in range(3):
            for species in range(2):
                if use.sum() < MIN_STRAIN_WINDOW_LAGS:
                    assert np.isnan(fast[block, species, j])
                else:
                    slope = np.polyfit(lag[use], msd[block, species, use, j], 1)[0]
                    assert fast[block, species, j] == pytest.approx(0.5 * slope, rel=1e-10)
    assert np.isnan(fast[..., 0]).all() and np.isnan(fast[..., -1]).all()  # γ̇ = 0, NaN
    with pytest.raises(ValueError, match="min_strain < max_strain"):
        diffusivity_in_strain_window(lag, msd, rates, 1.5, 0.5)


def test_a_strain_window_recovers_b_where_a_time_window_is_still_caged():
    lag = np.arange(81) * 0.05  # lags to 4, as the reference scene
    rates = np.array([0.15, 0.2, 0.4, 0.8])
    msd = np.stack([caged_msd(lag, r) for r in rates], axis=-1)
    by_strain = diffusivity_in_strain_window(lag, msd, rates, 0.5, 1.5)
    np.testing.assert_allclose(by_strain / rates, 0.04, rtol=1e-9)  # D = b γ̇ in every bin
    by_time = diffusivity_from_msd(lag, msd, fit_start=0.25)  # a window of τ ≥ 0.25 for all bins
    assert by_time[0] / rates[0] < 0.75 * 0.04  # the slow bin's cage biases D low
    assert by_time[-1] / rates[-1] == pytest.approx(0.04, rel=0.2)
