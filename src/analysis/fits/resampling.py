"""Delete-one-block jackknife of the fitted coefficients b and c.

A fitted coefficient is a non-linear function of the block means of every case it pools (the
per-point errors that weight the fit come from the same blocks).  Weighting by per-point
errors estimated from few blocks makes the fit's own error estimate too small (the weights
are noisy and correlated with the values), so, as for every non-linear quantity of the
fields (:mod:`analysis.fields.block_average`), the error of b and c is a delete-one-block jackknife:

    σ² = (n − 1)/n Σ_j (θ_(−j) − θ̄_(·))²,

θ_(−j) the coefficient refitted with block j left out of *every* case (a grouped jackknife:
the cases are independent runs, so block j of all cases together is one deletion group).
For the tracers a "block" is a run, an independent selection of tracers.  Each refit
repeats the whole procedure, weights included (the per-point errors are recomputed from the
remaining blocks): holding the weights at their full-data values misses the scatter that
noisy weights add to the estimate and gives 1σ intervals covering only ~40 % of synthetic
draws with four runs, against ~65 % when they are recomputed (tests/test_fits_synthetic.py).
The jackknife error has ≈ n − 1 degrees of freedom: with n blocks the 1σ interval covers
the true value with the probability of Student's t with n − 1 degrees of freedom (61 % for
n = 4, 66 % for n = 10).
"""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

from analysis.fields.profiles import rebuild_fields


def jackknife_stderr(replicates, axis: int | None = None):
    """Jackknife standard error from the leave-one-out estimates (NaN if any is NaN or n < 2).

    With ``axis`` the replicates run along that axis of an array (e.g. (replicate, y)
    profiles) and the error is returned per remaining element, NaN where any replicate is.
    """
    if axis is not None:
        r = np.moveaxis(np.asarray(replicates, dtype=float), axis, 0)
        n = r.shape[0]
        if n < 2:
            return np.full(r.shape[1:], np.nan)
        return np.sqrt((n - 1) / n * np.sum((r - r.mean(axis=0)) ** 2, axis=0))
    r = np.asarray(replicates, dtype=float).ravel()
    if r.size < 2 or not np.all(np.isfinite(r)):
        return math.nan
    return float(math.sqrt((r.size - 1) / r.size * np.sum((r - r.mean()) ** 2)))


def jackknife_covariance(first, second) -> float:
    a, b = np.asarray(first, dtype=float), np.asarray(second, dtype=float)
    if a.size < 2 or not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
        return math.nan
    return float((a.size - 1) / a.size * np.sum((a - a.mean()) * (b - b.mean())))


def has_block_means(ds: xr.Dataset) -> bool:
    return "block_number_density" in ds and "block" in ds.sizes


def leave_one_block_out(datasets, first_blocks: int | None = None):
    """Replicates of the fields of ``datasets``: replicate j has block j of every case left out.

    ``first_blocks`` restricts every case to its first k blocks first (error against run
    time).  Returns a list (one entry per block) of lists of Datasets, or None when a case
    stores no block means, the cases have different numbers of blocks, or fewer than two
    blocks remain.
    """
    datasets = list(datasets)
    if not datasets or not all(has_block_means(ds) for ds in datasets):
        return None
    counts = {ds.sizes["block"] for ds in datasets}
    if len(counts) != 1:
        return None
    n_all = counts.pop()
    n = n_all if first_blocks is None else min(first_blocks, n_all)
    if n < 2:
        return None
    return [[rebuild_fields(ds, [i for i in range(n) if i != j]) for ds in datasets]
            for j in range(n)]
