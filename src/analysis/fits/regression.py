"""Weighted least-squares fits with per-point errors, used by the b and c fits (§4.1, §4.2).

Two models:

* a line through the origin, y = s x (D = b γ̇, eq. 3.31; (m_H − 1) cosθ = cπ η v, eq. 3.28),
  fitted by :func:`fit_proportional`;
* a straight line, y = a + s x (c(φ), fig 5), fitted by :func:`fit_line`.

Weights are w_i = 1/σ_i².  When x has errors too, the *effective variance* σ_i² = σ_y,i² +
s² σ_x,i² is used and the slope iterated to convergence (Orear 1982).  For the line through
the origin

    s = Σ w x y / Σ w x²,     σ_s,stat² = 1 / Σ w x²,

and for the straight line the usual normal equations give a, s and their covariance.

Error model.  ``*_stderr_statistical`` assumes the per-point errors are right.  The reported
``*_stderr`` multiplies it by the Birge ratio sqrt(χ²/ν) (ν = n − number of parameters)
when that exceeds 1, never shrinking it: block errors from few blocks are themselves
uncertain, and a model that does not describe the points (χ²/ν ≫ 1) must not get the
error its point errors alone would suggest.  With ν = 0 only the statistical error exists.
When the point errors are right, the reported 1σ interval covers the true slope in about
68–72 % of repeated draws (the inflation is ≥ 1); when they are too small by a factor k, it
still covers it in ~68 % instead of the ~(68 %)^(1/k) of the statistical one.  Both
properties are tested on synthetic draws (tests/test_fits_synthetic.py).

Per-point errors of zero or NaN (a block error that could not be estimated) are replaced by
the median point error; a tiny error (a block error from few blocks that happen to agree)
would give one point all the weight, so ``error_floor`` (a fraction of the median point
error) bounds them below.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np


@dataclass(frozen=True)
class ProportionalFit:
    """Result of :func:`fit_proportional` (y = slope · x)."""

    slope: float
    slope_stderr: float
    slope_stderr_statistical: float
    chi2_reduced: float
    n_points: int

    def as_dict(self) -> dict:
        return {k: _json_number(v) for k, v in asdict(self).items()}


@dataclass(frozen=True)
class LineFit:
    """Result of :func:`fit_line` (y = intercept + slope · x)."""

    intercept: float
    slope: float
    intercept_stderr: float
    slope_stderr: float
    covariance: float
    intercept_stderr_statistical: float
    slope_stderr_statistical: float
    chi2_reduced: float
    n_points: int

    def as_dict(self) -> dict:
        return {k: _json_number(v) for k, v in asdict(self).items()}

    def value(self, x):
        return self.intercept + self.slope * np.asarray(x, dtype=float)

    def value_stderr(self, x):
        """Standard error of intercept + slope · x (with the intercept–slope covariance)."""
        x = np.asarray(x, dtype=float)
        var = self.intercept_stderr**2 + x**2 * self.slope_stderr**2 + 2 * x * self.covariance
        return np.sqrt(np.maximum(var, 0.0))


def _json_number(value):
    if isinstance(value, (int, np.integer)):
        return int(value)
    value = float(value)
    return value if math.isfinite(value) else None


def _clean(x, y, y_err, x_err):
    x = np.asarray(x, dtype=float).ravel()
    y = np.asarray(y, dtype=float).ravel()
    y_err = np.full_like(y, np.nan) if y_err is None else np.asarray(y_err, dtype=float).ravel()
    x_err = np.zeros_like(x) if x_err is None else np.asarray(x_err, dtype=float).ravel()
    if not (x.shape == y.shape == y_err.shape == x_err.shape):
        raise ValueError(f"x, y and their errors must have one shape, got {x.shape}, {y.shape}, "
                         f"{y_err.shape}, {x_err.shape}")
    keep = np.isfinite(x) & np.isfinite(y)
    return x[keep], y[keep], y_err[keep], np.nan_to_num(x_err[keep])


def _floored(err, error_floor):
    """Errors with NaN/zero replaced: unweighted if no error is known, else floored."""
    finite = np.isfinite(err) & (err > 0)
    if not finite.any():
        return np.ones_like(err), False
    median = float(np.median(err[finite]))
    # unknown (NaN) or zero errors get the median error: they carry information, not all of it
    err = np.where(finite, err, median)
    return np.maximum(err, (error_floor or 0.0) * median), True


def fit_proportional(x, y, y_err=None, x_err=None, error_floor: float = 0.0,
                     max_iterations: int = 100) -> ProportionalFit:
    """Weighted least-squares slope of y = slope · x (a line through the origin).

    Parameters
    ----------
    x, y : (n,) arrays of the points (NaN points are dropped).
    y_err, x_err : (n,) standard errors of y and x (None: unknown / exact).  Without any
        error the fit is unweighted and the error comes from the scatter alone.
    error_floor : smallest point error, as a fraction of the median point error.

    Returns
    -------
    :class:`ProportionalFit`; slope NaN with fewer than one usable point.
    """
    x, y, y_err, x_err = _clean(x, y, y_err, x_err)
    n = x.size
    if n == 0 or not np.any(x != 0):
        return ProportionalFit(math.nan, math.nan, math.nan, math.nan, int(n))
    y_sigma, weighted = _floored(y_err, error_floor)
    slope = float(np.sum(x * y) / np.sum(x * x))
    for _ in range(max_iterations):
        sigma2 = y_sigma**2 + (slope * x_err) ** 2 if weighted else y_sigma**2
        w = 1.0 / sigma2
        new = float(np.sum(w * x * y) / np.sum(w * x * x))
        converged = abs(new - slope) <= 1e-12 * max(abs(new), 1e-300)
        slope = new
        if converged:
            break
    sigma2 = y_sigma**2 + (slope * x_err) ** 2 if weighted else y_sigma**2
    w = 1.0 / sigma2
    stat = math.sqrt(1.0 / float(np.sum(w * x * x)))
    dof = n - 1
    chi2 = float(np.sum(w * (y - slope * x) ** 2))
    chi2_red = chi2 / dof if dof > 0 else math.nan
    if not weighted:
        # no point errors: the scatter is the only error estimate
        stat = stat * math.sqrt(chi2_red) if dof > 0 else math.nan
        return ProportionalFit(slope, stat, stat, math.nan, int(n))
    inflation = math.sqrt(max(chi2_red, 1.0)) if dof > 0 else 1.0
    return ProportionalFit(slope, stat * inflation, stat, chi2_red, int(n))


def fit_line(x, y, y_err=None, x_err=None, error_floor: float = 0.0,
             max_iterations: int = 100) -> LineFit:
    """Weighted least-squares straight line y = intercept + slope · x.

    Same arguments and error model as :func:`fit_proportional`; needs two distinct x
    values (NaN results otherwise).
    """
    x, y, y_err, x_err = _clean(x, y, y_err, x_err)
    n = x.size
    nan = math.nan
    if n < 2 or np.ptp(x) == 0:
        return LineFit(nan, nan, nan, nan, nan, nan, nan, nan, int(n))
    y_sigma, weighted = _floored(y_err, error_floor)
    slope = 0.0

    def solve(slope_guess):
        sigma2 = y_sigma**2 + (slope_guess * x_err) ** 2 if weighted else y_sigma**2
        w = 1.0 / sigma2
        s, sx, sxx = w.sum(), (w * x).sum(), (w * x * x).sum()
        sy, sxy = (w * y).sum(), (w * x * y).sum()
        det = s * sxx - sx**2
        a = (sxx * sy - sx * sxy) / det
        b = (s * sxy - sx * sy) / det
        cov = np.array([[sxx, -sx], [-sx, s]]) / det
        return float(a), float(b), cov, w

    for _ in range(max_iterations):
        a, new, cov, w = solve(slope)
        converged = abs(new - slope) <= 1e-12 * max(abs(new), 1e-300)
        slope = new
        if converged:
            break
    a, slope, cov, w = solve(slope)
    dof = n - 2
    chi2 = float(np.sum(w * (y - a - slope * x) ** 2))
    chi2_red = chi2 / dof if dof > 0 else nan
    if not weighted:
        scale = chi2_red if dof > 0 else nan
        cov = cov * scale
        return LineFit(a, slope, math.sqrt(cov[0, 0]), math.sqrt(cov[1, 1]), float(cov[0, 1]),
                       math.sqrt(cov[0, 0]), math.sqrt(cov[1, 1]), nan, int(n))
    inflation = max(chi2_red, 1.0) if dof > 0 else 1.0
    return LineFit(a, slope, math.sqrt(cov[0, 0] * inflation), math.sqrt(cov[1, 1] * inflation),
                   float(cov[0, 1] * inflation), math.sqrt(cov[0, 0]), math.sqrt(cov[1, 1]),
                   chi2_red, int(n))


def weighted_mean(values, errors, error_floor: float = 0.0) -> tuple[float, float]:
    """Inverse-variance weighted mean and its error (Birge-inflated like the fits)."""
    values = np.asarray(values, dtype=float).ravel()
    fit = fit_proportional(np.ones_like(values), values, errors, error_floor=error_floor)
    return fit.slope, fit.slope_stderr
