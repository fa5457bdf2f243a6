"""Mean square displacement in y of particles grouped by the bin they start in (§4.2, fig 7).

    MSD_k(τ) = < (y_i(t0 + τ) - y_i(t0))² >,   i in bin k at time t0,

averaged over particles and over time origins t0 spaced ``origin_every`` samples apart; the
self-diffusivity is half the slope of MSD against τ in the diffusive regime (τ ≥ fit_start),
D = ½ dMSD/dτ.  y is not periodic, so raw positions are already unwrapped.  Positions must be
passed in a fixed particle order (e.g. sorted by atom ID) at equally spaced sample times.

:class:`MSDByStartingBin` accumulates, per block of the production window, the sums needed
for MSD_k(τ) so that the diffusivity gets a block-average error like every other field.

The fit window is one time window [fit_start, max_lag] (:func:`diffusivity_from_msd`, what
the DEM job writes) or, in the analysis, a window of strain γ̇(y)τ per bin
(:func:`diffusivity_in_strain_window`, ``analysis.msd_strain_window`` of a scene).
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


#: fewest lags a bin's strain window must hold for its D to be fitted
MIN_STRAIN_WINDOW_LAGS = 5


def strain_window_starts_ends(shear_rate: np.ndarray, min_strain: float, max_strain: float):
    """(start, end) lag of every bin's strain window: min_strain/γ̇ and max_strain/γ̇ (NaN
    where γ̇ ≤ 0 or is not finite)."""
    rate = np.asarray(shear_rate, dtype=float)
    positive = np.isfinite(rate) & (rate > 0)
    safe = np.where(positive, rate, 1.0)
    return (np.where(positive, min_strain / safe, np.nan), np.where(positive, max_strain / safe, np.nan))


def diffusivity_in_strain_window(lag_times: np.ndarray, msd: np.ndarray, shear_rate: np.ndarray,
                                 min_strain: float, max_strain: float,
                                 min_lags: int = MIN_STRAIN_WINDOW_LAGS) -> np.ndarray:
    """D = ½ × slope of MSD(τ) per bin over the lags whose strain γ̇(y)τ lies in
    [min_strain, max_strain] (capped by the longest lag): a window set by the bin's own
    shear rate instead of one time window for the whole layer.

    In a slowly sheared bin a fixed time window can end before the particles have left
    their cages (strain ≪ 1, MSD still sub-diffusive, D too low), and in a fast one it
    reaches strains where D has settled lower: a window of fixed strain compares bins (and
    inclinations) at the same stage of their rearrangement.  ``msd`` is (..., n_lags, n)
    (lag axis −2, bins last), ``shear_rate`` (n,).  NaN in bins whose window holds fewer
    than ``min_lags`` lags (or γ̇ ≤ 0).
    """
    lag_times = np.asarray(lag_times, dtype=float)
    msd = np.asarray(msd, dtype=float)
    if not 0 <= min_strain < max_strain:
        raise ValueError(f"the strain window needs 0 <= min_strain < max_strain, got [{min_strain}, {max_strain}]")
    starts, ends = strain_window_starts_ends(shear_rate, min_strain, max_strain)
    out = np.full(msd.shape[:-2] + msd.shape[-1:], np.nan)
    for j in np.flatnonzero(np.isfinite(starts)):
        use = (lag_times >= starts[j]) & (lag_times <= ends[j] + 1e-9)
        if np.count_nonzero(use) < min_lags:
            continue
        t = lag_times[use]
        values = msd[..., j][..., use]
        t_centred = t - t.mean()
        out[..., j] = 0.5 * np.sum(values * t_centred, axis=-1) / np.sum(t_centred**2)
    return out
