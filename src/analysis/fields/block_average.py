"""Block averaging of correlated time series (Flyvbjerg & Petersen 1989).

The production window is split into ``n_blocks`` contiguous blocks, each much longer than
the correlation time of the sampled quantity, so that the block means are (nearly)
independent.  The estimate is the mean of the block means and its standard error is

    s = sqrt( Σ_b (x_b - x̄)² / (n_b (n_b - 1)) ).

Quantities that are non-linear functions of block means (ratios such as the number fraction
f = n_H / n, derivatives, viscosity |τ_xy|/γ̇) get a delete-one-block jackknife error.
"""

from __future__ import annotations

import warnings

import numpy as np


def block_mean_and_stderr(block_values: np.ndarray, axis: int = 0):
    """Mean over blocks and its standard error (NaN-aware, NaN where < 2 valid blocks)."""
    values = np.asarray(block_values, dtype=float)
    valid = np.sum(np.isfinite(values), axis=axis)
    with np.errstate(invalid="ignore", divide="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN bins stay NaN
        mean = np.nanmean(values, axis=axis) if values.size else np.nan
        spread = np.nanstd(values, axis=axis, ddof=1) if values.size else np.nan
        stderr = np.where(valid >= 2, spread / np.sqrt(np.maximum(valid, 1)), np.nan)
    return mean, stderr


def jackknife(function, block_arrays: dict[str, np.ndarray]):
    """Delete-one-block jackknife of ``function(**means)``.

    ``block_arrays`` maps argument names to arrays whose first axis is the block index;
    ``function`` receives the block-mean of each argument and returns an array.  Returns the
    estimate from all blocks and its jackknife standard error.
    """
    arrays = {k: np.asarray(v, dtype=float) for k, v in block_arrays.items()}
    n_blocks = next(iter(arrays.values())).shape[0]
    totals = {k: v.sum(axis=0) for k, v in arrays.items()}
    with np.errstate(invalid="ignore", divide="ignore"):
        full = np.asarray(function(**{k: t / n_blocks for k, t in totals.items()}), dtype=float)
        if n_blocks < 2:
            return full, np.full_like(full, np.nan)
        leave_one_out = np.stack([
            np.asarray(function(**{k: (totals[k] - arrays[k][b]) / (n_blocks - 1)
                                   for k in arrays}), dtype=float)
            for b in range(n_blocks)
        ])
        mean_loo = leave_one_out.mean(axis=0)
        variance = (n_blocks - 1) / n_blocks * np.sum((leave_one_out - mean_loo) ** 2, axis=0)
    return full, np.sqrt(variance)
