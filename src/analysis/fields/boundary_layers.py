"""The boundary layers of a measured flow, as the shapes the predictor takes
(:mod:`analysis.continuum._boundary`, issue 33 point 2).

From a flow's fields (bins of width Δy, y = 0 the plane through the highest base-particle
centre), with φ_b and I_b the means over its bulk bins (:mod:`analysis.fields.bulk_region`)
and I = γ̇ / sqrt(P/ρ) (3.36; ρ = 1/V for one species of unit mass, and for a mixture of equal
volumes the local ρ_mix = (1 + (m_H − 1) f)/V with f the bin's heavy number fraction, as the
predictor's 3.42 takes it):

* the solid coordinates of bin i, z_i = (Σ_{j<i} φ_j + ½ φ_i) Δy / φ_b from the base and
  ζ_i = (Σ_{j>i} φ_j + ½ φ_i) Δy / φ_b below the surface;
* the base layer: the bins below the bulk, s_φ = φ_i/φ_b and s_I = I_i/I_b at z_i, closed by
  the first bulk bin at 1;
* the surface layer: the occupied bins above the bulk, at ζ_i, closed by the last bulk bin at
  1; I there only where the bin is dense (φ ≥ surface_ratio φ_b), else the next deeper value
  (a nearly empty bin's P and γ̇ are noise);
* the slip length ℓ = v_0/γ̇_0 − y_0 of the lowest bin (centre y_0, velocity v_0, shear rate
  γ̇_0): its velocity extrapolated linearly to y = 0, over γ̇_0.

The predictor takes a single-species base flow's layers at the mixture's θ.  A mixture's own
layers are measured the same way: under a segregated mixture the base is heavy-rich and its
layer creeps more than a single-species flow's at the same θ (s_I 0.63 against 0.80 in the
lowest bin at 25°, m_H 3, f_T 0.5); benchmarks/boundary_layers.py gives the predictor a
mixture's own layers and those of the other mixtures at its θ, and measures the effect.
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
    """The shapes of the base and surface layers of the flow ``ds`` (module
    docstring), of one species or a mixture (its local ρ_mix in I).  Refused: a mixture
    without its heavy fraction, a flow without a bulk, or without a bin on either side of it."""
    mass_ratio = float(ds.attrs.get("mass_ratio", 1.0))
    if mass_ratio != 1.0 and "heavy_fraction" not in ds:
        raise BoundaryLayerError(f"{ds.attrs.get('case', 'the flow')}: a mixture (m_H "
                                 f"{mass_ratio:g}) without its heavy_fraction: its local density "
                                 "is unknown")
    width = float(ds.attrs["bin_width"])
    phi = np.nan_to_num(ds["packing_fraction"].values)
    # mass per particle volume over m_L/V: 1 for one species, 1 + (m_H − 1) f for a mixture
    relative_density = (1.0 + (mass_ratio - 1.0) * np.nan_to_num(ds["heavy_fraction"].values)
                        if mass_ratio != 1.0 else 1.0)
    mask = bulk_mask(ds, exclusion, surface_ratio)
    if not mask.any():
        raise BoundaryLayerError(f"{ds.attrs.get('case', 'the flow')}: no bulk bin")
    first, last = np.flatnonzero(mask)[[0, -1]]
    phi_b = float(np.mean(phi[mask]))
    rate = ds["shear_rate"].values
    pressure = ds["pressure"].values
    with np.errstate(invalid="ignore", divide="ignore"):
        inertial = rate / np.sqrt(pressure * PARTICLE_VOLUME / relative_density)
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
                f"H {float(ds.attrs.get('layer_height_nominal', math.nan)):g}"
                + (f", m_H {mass_ratio:g}" if mass_ratio != 1.0 else "") + ")"))
