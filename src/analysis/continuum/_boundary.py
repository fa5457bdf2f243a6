"""Boundary layers for the steady predictor: a measured φ(y) and I(y) near the base and the free
surface (issue 33, point 2).

The model of §3.3 has a uniform φ and I from its no-slip plane y = 0 to its free surface
(3.34, 3.41).  The DEM has neither: near the rough base and near the free surface its φ is
lower and its I different from the bulk's (a non-local effect that the local μ(I) rheology
does not contain), and its lowest bin slides.  Here the layers are taken from a measured
single-species flow at the same θ (:func:`analysis.fields.boundary_layers.measure_boundary_layers`)
as *shapes*, functions of the solid coordinate rather than of y, so that they carry over to a
layer of another height and composition:

    s_φ = φ/φ_bulk,   s_I = I/I_bulk,   as functions of z = ∫_0^y φ dy'/φ_bulk (from the base)
                                                 and ζ = ∫_y^top φ dy'/φ_bulk (below the surface)

(z and ζ: the heights of solid, in d of bulk packing, below and above a point).

Applying them to a uniform prediction.  The uniform model's height y_u is its solid
coordinate (φ uniform), z = y_u and ζ = H − y_u.  With the shape s(y_u) = s_φ,base(y_u)
s_φ,surface(H − y_u) the same solid is spread over

    y(y_u) = ∫_0^{y_u} dy'_u / s(y'_u)                                       (dy = dy_u / s)

so every amount per area is kept: the particle inventory (4.4), the mass above a point
M = ∫ φ ρ_mix dy (3.32) and hence τ_xy = −sinθ M and P ∝ M (3.33) at the same solid
coordinate.  In the combined model f depends on the weight fraction above, M/M(0), only
(4.2: T_E = b c π |τ_xy|, so k = κ/M), so the composition at a solid coordinate is the uniform
model's exactly, and the predicted f(y) differs from the uniform one only through the map.
The rheology's shear rate γ̇ = I sqrt(P/ρ_mix) (3.42) takes the measured I shape,

    γ̇(y) = s_I γ̇_u(y_u),   v_x(y) = v_slip + ∫_0^y γ̇ dy'                    (3.43 with slip)

with v_slip = ℓ γ̇(0), ℓ the measured flow's slip length (its v_x extrapolated to y = 0 over
its lowest bin's γ̇).  η = |τ_xy|/γ̇ and D = b γ̇ follow (3.39, 3.31); T_E = b c π |τ_xy| is
unchanged.  c stays at the bulk φ (the tracers' c(φ) is measured in the bulk).  This is an
empirical closure, not a non-local rheology: φ and I near the boundaries are not related by
φ(I) (3.34), and the shapes are taken from a single-species flow of another height (the layers
are a few d thick and set by the base and the surface, not by H: tested on the committed
H = 20 and 25 flows in benchmarks/boundary_layers.py).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import xarray as xr
from scipy.integrate import cumulative_trapezoid

__all__ = ["BoundaryLayers", "BoundaryLayerError", "with_boundary_layers"]


class BoundaryLayerError(ValueError):
    """Boundary-layer shapes that cannot be used (non-positive, non-finite, unordered)."""


def _shape_table(coordinate, shape, name: str) -> tuple[np.ndarray, np.ndarray]:
    z = np.asarray(coordinate, dtype=float)
    s = np.asarray(shape, dtype=float)
    if z.ndim != 1 or z.shape != s.shape:
        raise BoundaryLayerError(f"{name}: coordinate and shape must be 1-D arrays of one length")
    if z.size and (not np.all(np.isfinite(z)) or np.any(z < 0) or np.any(np.diff(z) <= 0)):
        raise BoundaryLayerError(f"{name}: the solid coordinate must be finite, >= 0 and increasing")
    if z.size and (not np.all(np.isfinite(s)) or np.any(s <= 0)):
        raise BoundaryLayerError(f"{name}: the shape must be finite and positive, got {s.tolist()}")
    return z, s


@dataclass(frozen=True)
class BoundaryLayers:
    """Measured shapes of the layers (module docstring), each a table over the solid
    coordinate (d) of the measured flow's bins in the layer, interpolated linearly: the first
    value held below its first point, 1 beyond its last (which is where the bulk begins, its
    value 1 for a continuous profile).

    base_solid_height, base_packing, base_inertial: z, s_φ, s_I near the base;
    surface_solid_depth, surface_packing, surface_inertial: ζ, s_φ, s_I below the surface
    (ζ increasing); slip_length: ℓ (d); source: where the shapes were measured."""

    base_solid_height: np.ndarray
    base_packing: np.ndarray
    base_inertial: np.ndarray
    surface_solid_depth: np.ndarray
    surface_packing: np.ndarray
    surface_inertial: np.ndarray
    slip_length: float = 0.0
    source: str = ""

    def __post_init__(self):
        z, s = _shape_table(self.base_solid_height, self.base_packing, "base packing shape")
        _shape_table(z, self.base_inertial, "base inertial-number shape")
        zeta, s = _shape_table(self.surface_solid_depth, self.surface_packing, "surface packing shape")
        _shape_table(zeta, self.surface_inertial, "surface inertial-number shape")
        if not math.isfinite(self.slip_length):
            raise BoundaryLayerError(f"slip length must be finite, got {self.slip_length!r}")

    @staticmethod
    def _profile(coordinate, table, values):
        x = np.asarray(coordinate, dtype=float)
        if table.size == 0:
            return np.ones_like(x)
        return np.interp(x, table, values, right=1.0)  # held below the first point

    def _shape(self, solid_height, solid_total: float, base, surface) -> np.ndarray:
        z = np.asarray(solid_height, dtype=float)
        return (self._profile(z, np.asarray(self.base_solid_height), np.asarray(base))
                * self._profile(solid_total - z, np.asarray(self.surface_solid_depth), np.asarray(surface)))

    def packing_shape(self, solid_height, solid_total: float) -> np.ndarray:
        """s_φ at the solid heights z of a layer holding ``solid_total`` d of solid."""
        return self._shape(solid_height, solid_total, self.base_packing, self.surface_packing)

    def inertial_shape(self, solid_height, solid_total: float) -> np.ndarray:
        """s_I at the solid heights z of a layer holding ``solid_total`` d of solid."""
        return self._shape(solid_height, solid_total, self.base_inertial, self.surface_inertial)

    def describe(self) -> str:
        base = np.asarray(self.base_packing)
        surface = np.asarray(self.surface_packing)
        return (f"boundary layers from {self.source or 'a measured flow'}: phi/phi_bulk "
                f"{', '.join(f'{v:.3f}' for v in base)} over the lowest {base.size} bins, "
                f"{', '.join(f'{v:.3f}' for v in surface)} below the surface; "
                f"slip length {self.slip_length:.3g} d")


def with_boundary_layers(prediction: xr.Dataset, layers: BoundaryLayers) -> xr.Dataset:
    """The uniform prediction of :func:`analysis.continuum.predict` (its ``y`` from 0 to its
    height H, the solid coordinate) mapped onto a layer with the measured boundary layers
    (module docstring).  The result has the same variables on the mapped heights; its
    ``height`` is the mapped layer's top, ``solid_height`` the uniform H."""
    if prediction.attrs.get("boundary_layers"):
        raise BoundaryLayerError("the prediction already has boundary layers")
    y_u = prediction["y"].values
    height = float(prediction.attrs["height"])
    if y_u.size < 3 or y_u[0] != 0.0 or not math.isclose(y_u[-1], height):
        raise BoundaryLayerError("the prediction must be on a grid from 0 to its height (n_points, not y)")
    s_phi = layers.packing_shape(y_u, height)
    s_inertial = layers.inertial_shape(y_u, height)
    y = cumulative_trapezoid(1.0 / s_phi, y_u, initial=0.0)
    out = prediction.copy(deep=True)
    rate = prediction["shear_rate"].values * s_inertial
    slip = layers.slip_length * float(rate[0])
    # v = v_slip + ∫γ̇ dy = v_slip + v_u + ∫ γ̇_u (s_I/s_φ − 1) dy_u: exact where the shapes are 1
    velocity = slip + prediction["velocity_x"].values + cumulative_trapezoid(
        prediction["shear_rate"].values * (s_inertial / s_phi - 1.0), y_u, initial=0.0)
    b = float(prediction.attrs["b"])
    updated = {
        "packing_fraction": prediction["packing_fraction"].values * s_phi,
        "inertial_number": prediction["inertial_number"].values * s_inertial,
        "shear_rate": rate,
        "velocity_x": velocity,
        "viscosity": prediction["viscosity"].values / s_inertial,  # |τ_xy|/γ̇, finite at the surface
        "diffusivity": b * rate,
    }
    for name, values in updated.items():
        out[name] = ("y", values, prediction[name].attrs)
        out[name].attrs["comment"] = (prediction[name].attrs.get("comment", "")
                                      + "; with the measured boundary layers")
    out = out.assign_coords(y=("y", y, prediction["y"].attrs))
    out.attrs.update({
        "height": float(y[-1]), "solid_height": height,
        "surface_velocity": float(velocity[-1]),
        "boundary_layers": layers.describe(),
        "boundary_layer_top_shift": float(y[-1] - height),
        "slip_velocity": slip,
    })
    return out
