"""The mixed zone of a segregated mixture: the height over which both species are present
(§4.2, fig 6c: "the thickness of the mixed region increases with the inclination angle").

Definition used here: the thickness of the layer in which f_low < f(y) < f_high (default
0.1 and 0.9), from the two heights where the number fraction profile f(y) of the heavy
species crosses f_high (coming up from the heavy-rich base) and f_low (going on up into the
light-rich top), each by linear interpolation between bin centres:

    w = y(f_low) − y(f_high),

searched from the base upwards (the lowest crossing of each level), inside the bins that
hold particles.  Error: each crossing's height moves by δf / |df/dy| for an error δf of f at
the crossing (interpolated from the bins' errors), the two in quadrature.  Where f never
reaches f_high (a mixture not fully segregated at its base, e.g. the paper's m_H 1.5) or
never drops below f_low, the zone reaches the base or the surface and the thickness is
only a lower bound (``bounded`` False).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import xarray as xr

#: the levels of f bounding the mixed zone
MIXED_LOW, MIXED_HIGH = 0.1, 0.9


@dataclasses.dataclass(frozen=True)
class MixedZone:
    """Thickness w (d) of the mixed zone, its error, its lower and upper edge, and whether
    both edges were found (else w is a lower bound)."""

    thickness: float
    stderr: float
    lower: float
    upper: float
    bounded: bool


def _crossing(y, f, err, level: float):
    """(height, error) of the lowest downward crossing of ``level`` by f(y), or None."""
    for k in range(len(y) - 1):
        if f[k] >= level > f[k + 1]:
            weight = (f[k] - level) / (f[k] - f[k + 1])
            height = y[k] + weight * (y[k + 1] - y[k])
            slope = abs(f[k + 1] - f[k]) / (y[k + 1] - y[k])
            df = (1 - weight) * err[k] + weight * err[k + 1]
            return float(height), float(df / slope)
    return None


def mixed_zone(y, heavy_fraction, heavy_fraction_stderr, low: float = MIXED_LOW,
               high: float = MIXED_HIGH) -> MixedZone:
    """The mixed zone of the profile f(y) (bins without particles left out: NaN)."""
    y, f = np.asarray(y, dtype=float), np.asarray(heavy_fraction, dtype=float)
    err = np.nan_to_num(np.asarray(heavy_fraction_stderr, dtype=float), nan=0.0)
    keep = np.isfinite(f)
    y, f, err = y[keep], f[keep], err[keep]
    if y.size < 2:
        raise ValueError("mixed zone: fewer than two bins with particles")
    upper_edge = _crossing(y, f, err, low)
    lower_edge = _crossing(y, f, err, high) if f[0] >= high else None
    bounded = upper_edge is not None and lower_edge is not None
    lower, lower_err = lower_edge if lower_edge is not None else (float(y[0]), 0.0)
    upper, upper_err = upper_edge if upper_edge is not None else (float(y[-1]), 0.0)
    return MixedZone(thickness=upper - lower, stderr=math.hypot(lower_err, upper_err),
                     lower=lower, upper=upper, bounded=bounded)


def dataset_mixed_zone(ds: xr.Dataset, low: float = MIXED_LOW,
                       high: float = MIXED_HIGH) -> MixedZone:
    """The mixed zone of a mixture's fields file (its ``heavy_fraction`` and errors)."""
    return mixed_zone(ds["y"].values, ds["heavy_fraction"].values,
                      ds["heavy_fraction_stderr"].values, low, high)
