"""The boundary layers of a measured single-species flow, as the shapes the predictor takes
(:mod:`analysis.continuum._boundary`, issue 33 point 2).

From a base flow's fields (bins of width Δy, y = 0 the plane through the highest base-particle
centre), with φ_b and I_b the means over its bulk bins (:mod:`analysis.fields.bulk_region`)
and I = γ̇ / sqrt(P/ρ) (3.36; ρ = 1/V, one species of unit mass):

* the solid coordinates of bin i, z_i = (Σ_{j<i} φ_j + ½ φ_i) Δy / φ_b from the base and
  ζ_i = (Σ_{j>i} φ_j + ½ φ_i) Δy / φ_b below the surface;
* the base layer: the bins below the bulk, s_φ = φ_i/φ_b and s_I = I_i/I_b at z_i, closed by
  the first bulk bin at 1;
* the surface layer: the occupied bins above the bulk, at ζ_i, closed by the last bulk bin at
  1; I there only where the bin is dense (φ ≥ surface_ratio φ_b), else the next deeper value
  (a nearly empty bin's P and γ̇ are noise);
* the slip length ℓ = v_0/γ̇_0 − y_0 of the lowest bin (centre y_0, velocity v_0, shear rate
  γ̇_0): its velocity extrapolated linearly to y = 0, over γ̇_0.
"""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

from analysis.continuum import PARTICLE_VOLUME, BoundaryLayerError, BoundaryLayers
from analysis.fields.bulk_region import bulk_mask

__all__ = ["measure_boundary_layers"]


def _held(values: np.ndarray, valid: np.ndarray, name: str) -> np.ndarray:
    """``values`` with each invalid entry replaced by the nearest valid one before it."""
    out = values.copy()
    if not valid.any():
        raise BoundaryLayerError(f"{name}: no bin with a usable value")
    last = values[np.flatnonzero(valid)[0]]
    for i in range(values.size):
        if valid[i]:
            last = values[i]
        else:
            out[i] = last
    return out


def measure_boundary_layers(ds: xr.Dataset, exclusion: float, surface_ratio: float = 0.5) -> BoundaryLayers:
    """The shapes of the base and surface layers of the single-species flow ``ds`` (module
    docstring).  Refused: a mixture (the shapes are a flow's, not a composition's), a flow
    without a bulk, or without a bin on either side of it."""
    if "heavy_fraction" in ds and float(ds.attrs.get("mass_ratio", 1.0)) != 1.0:
        raise BoundaryLayerError(f"{ds.attrs.get('case', 'the flow')}: a mixture; the boundary "
                                 "layers are measured on a single-species base flow")
    width = float(ds.attrs["bin_width"])
    phi = np.nan_to_num(ds["packing_fraction"].values)
    mask = bulk_mask(ds, exclusion, surface_ratio)
    if not mask.any():
        raise BoundaryLayerError(f"{ds.attrs.get('case', 'the flow')}: no bulk bin")
    first, last = np.flatnonzero(mask)[[0, -1]]
    phi_b = float(np.mean(phi[mask]))
    rate = ds["shear_rate"].values
    pressure = ds["pressure"].values
    with np.errstate(invalid="ignore", divide="ignore"):
        inertial = rate / np.sqrt(pressure * PARTICLE_VOLUME)
    bulk_inertial = inertial[mask]
    if not np.all(np.isfinite(bulk_inertial)) or np.any(bulk_inertial <= 0):
        raise BoundaryLayerError(f"{ds.attrs.get('case', 'the flow')}: the bulk inertial number "
                                 "is not finite and positive")
    inertial_b = float(np.mean(bulk_inertial))
    solid = phi * width / phi_b
    height = np.cumsum(solid) - 0.5 * solid
    depth = np.cumsum(solid[::-1])[::-1] - 0.5 * solid
    usable = np.isfinite(inertial) & (inertial > 0) & (phi >= surface_ratio * phi_b)
    shape_inertial = _held(np.where(usable, inertial / inertial_b, np.nan), usable, "inertial number")
    occupied = np.flatnonzero(phi > 0)
    top = int(occupied[-1]) if occupied.size else last
    if first == 0 or top == last:
        raise BoundaryLayerError(f"{ds.attrs.get('case', 'the flow')}: no bin below or above "
                                 "the bulk to measure a boundary layer in")
    base = np.arange(0, first + 1)
    surface = np.arange(top, last - 1, -1)  # from the surface down, ζ increasing
    base_packing = np.append(phi[:first] / phi_b, 1.0)
    base_inertial = np.append(shape_inertial[:first], 1.0)
    surface_packing = np.append(phi[surface[:-1]] / phi_b, 1.0)
    # the surface's I: a sparse bin takes the next deeper usable value (the bulk's 1 first)
    upward = np.concatenate(([1.0], np.where(usable, inertial / inertial_b, np.nan)[last + 1:top + 1]))
    held = _held(upward, np.concatenate(([True], usable[last + 1:top + 1])), "surface inertial number")
    surface_inertial = np.append(held[1:][::-1], 1.0)
    v0, rate0, y0 = float(ds["velocity_x"].values[0]), float(rate[0]), float(ds["y"].values[0])
    if not (math.isfinite(v0) and math.isfinite(rate0) and rate0 > 0):
        raise BoundaryLayerError(f"{ds.attrs.get('case', 'the flow')}: the lowest bin has no "
                                 "positive shear rate for a slip length")
    return BoundaryLayers(
        base_solid_height=height[base], base_packing=base_packing, base_inertial=base_inertial,
        surface_solid_depth=depth[surface], surface_packing=surface_packing,
        surface_inertial=surface_inertial, slip_length=v0 / rate0 - y0,
        source=(f"{ds.attrs.get('case', 'a base flow')} (theta {float(ds.attrs['theta_deg']):g} deg, "
                f"H {float(ds.attrs.get('layer_height_nominal', math.nan)):g})"))
