"""Mean square displacement in y of particles grouped by the bin they start in (§4.2, fig 7).

    MSD_k(τ) = < (y_i(t0 + τ) - y_i(t0))² >,   i in bin k at time t0,

averaged over particles and over time origins t0 spaced ``origin_every`` samples apart; the
self-diffusivity is half the slope of MSD against τ in the diffusive regime (τ ≥ fit_start),
D = ½ dMSD/dτ.  y is not periodic, so raw positions are already unwrapped.  Positions must be
passed in a fixed particle order (e.g. sorted by atom ID) at equally spaced sample times.

:class:`MSDByStartingBin` accumulates, per block of the production window, the sums needed
for MSD_k(τ) so that the diffusivity gets a block-average error like every other field.
"""

from __future__ import annotations

from collections import deque

import numpy as np


class MSDByStartingBin:
    """Streaming MSD accumulator.

    Parameters
    ----------
    bin_edges : (n_bins + 1,) array of y bin edges
    max_lag : number of sample intervals of the longest lag
    origin_every : samples between time origins
    n_blocks : number of blocks; :meth:`add_sample` takes the block of the *origin*
    groups : (n_particles,) int array of species labels (0 light, 1 heavy) or None
    n_groups : number of groups
    """

    def __init__(self, bin_edges, max_lag: int, origin_every: int, n_blocks: int,
                 groups=None, n_groups: int = 1):
        self.bin_edges = np.asarray(bin_edges, dtype=float)
        self.n_bins = len(self.bin_edges) - 1
        self.max_lag = int(max_lag)
        self.origin_every = int(origin_every)
        self.n_groups = int(n_groups)
        self.groups = None if groups is None else np.asarray(groups, dtype=int)
        shape = (n_blocks, self.n_groups, self.max_lag + 1, self.n_bins)
        self.sum_sq = np.zeros(shape)
        self.count = np.zeros(shape)
        self._origins: deque = deque()  # (sample index, block, y0, start bin index)
        self._sample = 0

    def add_sample(self, y: np.ndarray, block: int | None) -> None:
        """Add the positions at the next sample time; ``block=None`` starts no origin."""
        y = np.asarray(y, dtype=float)
        if block is not None and self._sample % self.origin_every == 0:
            start_bin = np.digitize(y, self.bin_edges) - 1
            self._origins.append((self._sample, block, y.copy(), start_bin))
        for origin_sample, origin_block, y0, start_bin in self._origins:
            lag = self._sample - origin_sample
            valid = (start_bin >= 0) & (start_bin < self.n_bins)
            dy2 = (y - y0) ** 2
            group = self.groups if self.groups is not None else np.zeros(len(y), dtype=int)
            index = group[valid] * self.n_bins + start_bin[valid]
            size = self.n_groups * self.n_bins
            self.sum_sq[origin_block, :, lag, :] += np.bincount(
                index, weights=dy2[valid], minlength=size).reshape(self.n_groups, self.n_bins)
            self.count[origin_block, :, lag, :] += np.bincount(
                index, minlength=size).reshape(self.n_groups, self.n_bins)
        while self._origins and self._sample - self._origins[0][0] >= self.max_lag:
            self._origins.popleft()
        self._sample += 1

    def msd(self) -> np.ndarray:
        """(n_blocks, n_groups, max_lag + 1, n_bins) MSD per block (NaN where no data)."""
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(self.count > 0, self.sum_sq / np.maximum(self.count, 1), np.nan)


def diffusivity_from_msd(lag_times: np.ndarray, msd: np.ndarray, fit_start: float) -> np.ndarray:
    """D = ½ × least-squares slope of MSD(τ) for τ ≥ fit_start (lag axis = -2).

    A straight line with free intercept is fitted, so the ballistic start and the offset it
    leaves do not bias the slope.  Works on any leading axes; NaN where data are missing.
    """
    lag_times = np.asarray(lag_times, dtype=float)
    use = lag_times >= fit_start
    if np.count_nonzero(use) < 2:
        raise ValueError("need at least two lags at or after fit_start to fit the MSD slope")
    t = lag_times[use]
    values = np.moveaxis(np.asarray(msd, dtype=float), -2, -1)[..., use]
    t_centred = t - t.mean()
    slope = np.sum(values * t_centred, axis=-1) / np.sum(t_centred**2)
    return 0.5 * slope
