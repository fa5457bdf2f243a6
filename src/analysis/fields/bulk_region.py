"""The bulk of a flowing layer: bins away from the base and from the free surface (§4.2).

The paper leaves the bins near the base and near the free surface out of its fits ("Data near
the free surface and the base are omitted", fig 12; tracers near the boundaries omitted at low
θ, §4.1).  Here that is made explicit and data-driven:

* the bulk packing fraction φ_bulk is the median of φ over the occupied bins with
  φ ≥ ½ max φ (the dense part of the profile);
* the free surface y_s is where φ(y), interpolated linearly between bin centres, first falls
  below ``surface_ratio`` · φ_bulk going up from the densest part (ratio ½ by default);
* the bulk is exclusion ≤ y ≤ y_s − exclusion, with ``exclusion`` ≈ 3 d in the paper's
  20–25 d layers (configurable per scene: ``analysis.bulk_exclusion``; y = 0 is the plane
  through the highest base-particle centre).

The same bulk is used by every fit, by the comparison of predictor and DEM, and by the
error-against-run-time analysis.
"""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

#: bins within this distance (d) of the base and of the free surface are left out of the
#: driver's decisions during a run (the bracket's comparison of f(y), the stop at a target
#: error): a surface bin holds a handful of particles.  Fixed rather than the analysis'
#: configurable ``bulk_exclusion``, so that an analysis setting never changes a trajectory.
RUN_CONTROL_EXCLUSION = 1.0


def bulk_packing_fraction(packing_fraction) -> float:
    """Median φ over the dense bins (φ ≥ ½ max φ); NaN for an empty profile."""
    phi = np.asarray(packing_fraction, dtype=float)
    phi = phi[np.isfinite(phi)]
    if phi.size == 0 or np.max(phi) <= 0:
        return math.nan
    return float(np.median(phi[phi >= 0.5 * np.max(phi)]))


def free_surface_height(y, packing_fraction, surface_ratio: float = 0.5) -> float:
    """Height y_s where φ first drops below ``surface_ratio`` · φ_bulk above the dense layer.

    ``y`` are bin centres (d); linear interpolation between the last bin above the threshold
    and the first one below it.  If φ never drops below the threshold, the top edge of the
    occupied bins (last centre + half a bin) is returned.
    """
    y = np.asarray(y, dtype=float)
    phi = np.nan_to_num(np.asarray(packing_fraction, dtype=float), nan=0.0)
    phi_bulk = bulk_packing_fraction(packing_fraction)
    if not math.isfinite(phi_bulk):
        return math.nan
    threshold = surface_ratio * phi_bulk
    start = int(np.argmax(phi))
    below = np.flatnonzero(phi[start:] < threshold)
    if below.size == 0:
        half_bin = 0.5 * (y[1] - y[0]) if y.size > 1 else 0.5
        return float(y[-1] + half_bin)
    j = start + int(below[0])
    i = j - 1
    # φ(y_i) ≥ threshold > φ(y_j): linear crossing
    frac = (phi[i] - threshold) / (phi[i] - phi[j])
    return float(y[i] + frac * (y[j] - y[i]))


def bulk_bins(y, packing_fraction, exclusion: float, surface_ratio: float = 0.5) -> np.ndarray:
    """Boolean mask over the bin centres ``y``: exclusion ≤ y ≤ y_s − exclusion."""
    y = np.asarray(y, dtype=float)
    surface = free_surface_height(y, packing_fraction, surface_ratio)
    return (y >= exclusion) & (y <= surface - exclusion)


def bulk_limits(ds: xr.Dataset, exclusion: float, surface_ratio: float = 0.5) -> tuple[float, float]:
    """(lower, upper) heights of the bulk of the fields ``ds`` (see module docstring)."""
    surface = free_surface_height(ds["y"].values, ds["packing_fraction"].values, surface_ratio)
    return float(exclusion), float(surface - exclusion)


def bulk_mask(ds: xr.Dataset, exclusion: float, surface_ratio: float = 0.5) -> np.ndarray:
    """Boolean mask over ``ds.y``: bin centres inside the bulk."""
    return bulk_bins(ds["y"].values, ds["packing_fraction"].values, exclusion, surface_ratio)


def bulk_mean_packing_fraction(ds: xr.Dataset, exclusion: float, surface_ratio: float = 0.5) -> tuple[float, float]:
    """Mean φ over the bulk bins of the fields ``ds`` and its standard error (the bins'
    errors combined as independent); (NaN, NaN) without a bulk bin."""
    mask = bulk_mask(ds, exclusion, surface_ratio)
    phi = ds["packing_fraction"].values[mask]
    err = ds["packing_fraction_stderr"].values[mask] if "packing_fraction_stderr" in ds else np.full(phi.shape, np.nan)
    ok = np.isfinite(phi)
    if not ok.any():
        return math.nan, math.nan
    return float(np.mean(phi[ok])), float(np.sqrt(np.nansum(err[ok] ** 2)) / ok.sum())


#: bulk exclusion (d) of the layering diagnostic: the paper's ~3 d, where the base's own
#: layering has died out
LAYERING_EXCLUSION = 3.0
#: relative bin-to-bin spread of the bulk φ above which a flow is flagged as layered
#: (ordered into sliding planes).  Measured: disordered H = 20 base flows in a 6 d × 6 d box
#: 0.9–1.5 % (θ 28°–22°); the reference scene's H = 25 mixture in the same box, which ordered
#: (D/γ̇ 0.007 against 0.036–0.045 in the base flows), 9.8 %.
LAYERING_LIMIT = 0.05


def packing_fraction_variation(ds: xr.Dataset, exclusion: float = LAYERING_EXCLUSION,
                               surface_ratio: float = 0.5) -> float:
    """Standard deviation over mean of φ over the bulk bins (NaN with fewer than 3 bulk
    bins): about 1 % in a disordered dense flow; a flow ordered into planes that slide over
    each other shows φ oscillating from bin to bin (the layer spacing against the bin width),
    several times more."""
    phi = ds["packing_fraction"].values[bulk_mask(ds, exclusion, surface_ratio)]
    phi = phi[np.isfinite(phi)]
    if phi.size < 3 or np.mean(phi) <= 0:
        return math.nan
    return float(np.std(phi) / np.mean(phi))
