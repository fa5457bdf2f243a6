"""Continuum model of density segregation in a dense chute flow (Tripathi & Khakhar 2013, §3).

Dimensionless with table 1 (mass m_L, length d, time (d/g)^1/2, force m_L g); particle
volume V = π/6; y is the height above the rough base, H the layer thickness, θ the
inclination, m_H the heavy/light mass ratio, f the number fraction of heavy particles and
f_T its layer average.

Segregation (§3.1-3.2)
    j^H = n f (1 − f) (m_H − 1) g_y / ξ_H,  ξ_H = c π η                           (3.15)
    j^H = n f (1 − f) D (m_H − 1) g_y / T_E, T_E = D ξ_H = c π η D              (3.16, 3.17)
    j^D = −n D ∂f/∂y                                                               (3.20)
    ∂(n f)/∂t = −∂(j^H + j^D)/∂y                                                   (3.21)
with g_y = −cosθ and D = b γ̇ (3.24, 3.31).  At steady state j^H + j^D = 0 (3.22):
    [f (1 − f)]^{-1} df/dy = −(m_H − 1) cosθ / T_E                                (3.23, 3.29)

Flow and rheology (§3.3, table 2)
    τ_xy = −sinθ ∫_y^H φ ρ_mix dy                                                  (3.32)
    P    = cosθ (1 − a tanθ) ∫_y^H φ ρ_mix dy                                      (3.33)
    φ    = φ_max − (φ_max − φ_min) I                                                (3.34)
    ρ_mix = [f m_H + (1 − f)] / V                                                   (3.35)
    I = γ̇ / sqrt(P/ρ_mix),  |τ_xy| = μ(I) P,  μ(I) = μ_s + (μ_m − μ_s)/(I_0/I + 1)  (3.36-3.38)
    η = μ P/γ̇ = |τ_xy|/γ̇                                                            (3.39)
    μ = tanθ / (1 − a tanθ)  ⇒  I = I_0 (μ − μ_s)/(μ_m − μ)                         (3.40, 3.41)
    γ̇ = I sqrt(P/ρ_mix),   v_x(y) = ∫_0^y γ̇ dy  (no slip)                          (3.42, 3.43)
Combined model (§4.3): T_E = b c π |τ_xy|, so
    [f (1 − f)]^{-1} df/dy = −(m_H − 1) cosθ / (b c π |τ_xy|) = −k(y)              (4.2)
    f = α e^{−∫_0^y k dy} / (1 + α e^{−∫_0^y k dy}),   (1/H) ∫_0^H f dy = f_T        (4.3, 4.4)

Solution method (:func:`predict`).  The paper iterates table 5 (fixed point on f, α raised
in steps of 0.1).  Here the structure is used instead: μ, I and φ are constants, τ_xy =
−sinθ M with M(y) the mass above y, so k = κ/M, κ = (m_H − 1)/(b c π tanθ).  With the logit
L = ln[f/(1 − f)] and β = κ V/φ, (4.2) together with dM/dy = −φ ρ_mix becomes
dL/d ln M = β / [1 + (m_H − 1) f], which integrates to

    L + (m_H − 1) ln(1 + e^L) = ln α + (m_H − 1) ln(1 + α) + β ln(M/M0),

with M0 = φ H [1 + (m_H − 1) f_T]/V fixed by (4.4).  The depth, inventory and velocity are
then quadratures of explicit functions of L (composite Gauss–Legendre, exact exponential
tails at the free surface where k diverges and f ∝ (H − y)^β → 0); ln α is the root of one
monotone scalar equation.  f is converged to ~1e-13 and the inventory to ~1e-15.  A
consequence worth noting: H drops out, f depends on y/H only.

Time dependence (:func:`evolve`): conservative finite volumes for (3.21) with an
exclusion-process / Scharfetter–Gummel flux that is exact at steady state, backward Euler
(stable for any Δt and Péclet number), flow coefficients from the quasi-steady flow of the
current composition.

Public API
----------
predict(theta_deg, mass_ratio, heavy_fraction, height, b=0.041, c=3.0, rheology=None, *,
        n_points=1001, y=None) -> xarray.Dataset
evolve(theta_deg, mass_ratio, heavy_fraction, height, t_end, initial="heavy_on_top", *,
       b=0.041, c=3.0, rheology=None, n_cells=200, dt="auto", n_output=101, times=None)
       -> xarray.Dataset
segregation_flux(heavy_fraction, mass_ratio, theta_deg, viscosity, c=3.0,
                 number_density=1.0) -> ndarray                                   (3.15)
with_boundary_layers(prediction, BoundaryLayers) -> xarray.Dataset (measured layers near the
base and the surface mapped onto a prediction: analysis.continuum._boundary)
flowing_range(rheology=None) -> dict;  Rheology, TABLE2; read_rheology_file(path) -> Rheology
(a fit file of analysis.fits.rheology: ``rheology=`` of predict and evolve also takes its path)
Command line: ``python -m analysis.continuum --theta 25 --mass-ratio 3 --heavy-fraction 0.5
--height 25 [--b 0.041 --c 3] --out prediction.nc``
"""

from __future__ import annotations

import math

import numpy as np

from analysis.continuum._boundary import BoundaryLayerError, BoundaryLayers, with_boundary_layers
from analysis.continuum._drag_law import ClippedLinearDrag
from analysis.continuum._evolve import PAPER_C, evolve
from analysis.continuum._predict import predict
from analysis.continuum._rheology import (
    PARTICLE_VOLUME,
    TABLE2,
    Rheology,
    RheologyFileError,
    flowing_range,
    read_rheology_file,
)

__all__ = [
    "BoundaryLayerError",
    "BoundaryLayers",
    "with_boundary_layers",
    "ClippedLinearDrag",
    "predict",
    "evolve",
    "segregation_flux",
    "flowing_range",
    "Rheology",
    "RheologyFileError",
    "read_rheology_file",
    "TABLE2",
    "PARTICLE_VOLUME",
]


def segregation_flux(heavy_fraction, mass_ratio, theta_deg, viscosity, c=PAPER_C,
                     number_density=1.0):
    """Segregation flux (3.15) in the y direction (positive upwards, dimensionless):

        j^H = n f (1 − f) (m_H − 1) g_y / (c π η),   g_y = −cosθ.

    Zero for f = 0, f = 1 and m_H = 1; symmetric under f → 1 − f; negative (downwards) for
    m_H > 1.
    """
    f = np.asarray(heavy_fraction, dtype=float)
    eta = np.asarray(viscosity, dtype=float)
    g_y = -math.cos(math.radians(float(theta_deg)))
    return number_density * f * (1.0 - f) * (float(mass_ratio) - 1.0) * g_y / (c * math.pi * eta)
