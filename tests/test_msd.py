"""MSD by starting bin (fig 7) against a naive loop and an analytic random walk."""

import numpy as np
import pytest

from analysis.msd import MSDByStartingBin, diffusivity_from_msd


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
