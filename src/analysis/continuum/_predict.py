"""Steady flow and segregation profiles of a mixture layer (§3.3 and §4.3, table 5).

See the package docstring for the equations.  The profile is obtained from the exact
reduction implemented in :mod:`._steady` (no fixed-point loop, no α increments); the flow
fields then follow in closed form from f(y) and the mass above, M(y).
"""

from __future__ import annotations

import math
from typing import Callable, Mapping

import numpy as np
import xarray as xr
from scipy.integrate import simpson
from scipy.special import expit

from analysis.continuum._rheology import (
    PARTICLE_VOLUME,
    Rheology,
    flow_constants,
    flowing_range,
    resolve_rheology,
)
from analysis.continuum._steady import SteadyCore
from analysis.continuum._validate import check_inputs, resolve_c
from analysis.core.paper import DIFFUSIVITY_SLOPE, DRAG_COEFFICIENT
from analysis.core.variables import describe

#: the paper's b (fig 12) and c (fig 5): the defaults of the model's coefficients
PAPER_B, PAPER_C = DIFFUSIVITY_SLOPE.value, DRAG_COEFFICIENT.value

__all__ = ["predict", "steady_parameters"]

V = PARTICLE_VOLUME

#: the model's equation for each output (units and long names: analysis.core.variables)
_EQUATION = {
    "heavy_fraction": "eqs 4.3-4.4",
    "packing_fraction": "constant phi (3.34)",
    "inertial_number": "constant I (3.41)",
    "shear_stress": "tau_xy = -sin(theta) M(y) (3.32), negative",
    "pressure": "P (3.33)",
    "shear_rate": "(3.42)",
    "velocity_x": "no slip at the base (3.43)",
    "viscosity": "eta = |tau_xy| / shear rate (3.39)",
    "diffusivity": "binary diffusivity D = b shear rate (3.31)",
    "effective_temperature": "T_E = c pi eta D = b c pi |tau_xy| (3.30, 4.2)",
    "mass_above": "M = int_y^H phi rho_mix dy",
}


def steady_parameters(theta_deg, mass_ratio, b, c, rheology):
    """Constants of the steady problem: flow constants, c value/description and
    β1 = V/(b c π tanθ φ) so that the surface exponent is β = (m_H − 1) β1."""
    rh = resolve_rheology(rheology)
    fc = flow_constants(theta_deg, rh)
    c_val, c_desc = resolve_c(c, fc.packing_fraction)
    beta1 = V / (b * c_val * math.pi * fc.tan * fc.packing_fraction)
    return rh, fc, c_val, c_desc, beta1


def _output_grid(height: float, n_points, y) -> np.ndarray:
    if y is not None:
        yy = np.asarray(y, dtype=float)
        if yy.ndim != 1 or yy.size < 1:
            raise ValueError("y must be a non-empty 1-D array of heights")
        if not np.all(np.isfinite(yy)) or np.any(yy < 0) or np.any(yy > height):
            raise ValueError(f"y must lie in [0, height={height}]")
        if yy.size > 1 and np.any(np.diff(yy) <= 0):
            raise ValueError("y must be strictly increasing")
        return yy
    if isinstance(n_points, bool) or int(n_points) != n_points or n_points < 2:
        raise ValueError(f"n_points must be an integer >= 2, got {n_points!r}")
    yy = np.linspace(0.0, height, int(n_points))
    yy[-1] = height
    return yy


def case_attributes(fc, mass_ratio, heavy_fraction, height, b, c, c_description,
                    rheology: Rheology) -> dict:
    """Attributes that say which case and which model coefficients an output is for (the
    steady prediction and the time-dependent model alike)."""
    return {
        "theta_deg": float(fc.theta_deg),
        "mass_ratio": mass_ratio,
        "heavy_fraction_total": heavy_fraction,
        "height": height,
        "b": b,
        "c": float(c),
        "c_description": c_description,
        **rheology.as_attrs(),
    }


def predict(
    theta_deg: float,
    mass_ratio: float,
    heavy_fraction: float,
    height: float,
    b: float = PAPER_B,
    c: float | Callable[[float], float] = PAPER_C,
    rheology: Rheology | Mapping[str, float] | None = None,
    *,
    n_points: int = 1001,
    y: np.ndarray | None = None,
    panel_width: float = 1.0,
    gauss_points: int = 8,
) -> xr.Dataset:
    """Steady profiles of a binary mixture layer on a rough incline (paper §3.3, §4.3).

    Parameters
    ----------
    theta_deg : inclination θ in degrees, strictly inside the flowing range of the
        rheology (see :func:`flowing_range`; 19.72° < θ < 34.89° with table 2).
    mass_ratio : m_H = m_heavy/m_light (> 0; 1 gives no segregation, < 1 lets the
        "heavy" species rise).
    heavy_fraction : f_T, total number fraction of heavy particles (4.4), in [0, 1].
    height : layer thickness H in particle diameters (> 0).
    b : diffusivity coefficient, D = b γ̇ (3.31).
    c : Stokes-law coefficient of the drag F_d = cπηvd, a number or a callable c(φ) (φ is
        uniform in this model, so it is evaluated once).
    rheology : None (table 2), a :class:`Rheology`, or a mapping overriding table-2 entries.
    n_points : number of uniformly spaced output heights from 0 to H (ignored if ``y``).
    y : explicit increasing output heights in [0, H].
    panel_width, gauss_points : quadrature resolution (max change of the logit and of
        ln M per panel; Gauss–Legendre points per panel).  The defaults (1, 8) give
        ~1e-13; see benchmarks/continuum_predictor.py for error against cost.

    Returns
    -------
    xarray.Dataset with coordinate ``y`` and variables heavy_fraction, packing_fraction,
    inertial_number, shear_stress, pressure, shear_rate, velocity_x, viscosity,
    diffusivity, effective_temperature, mass_above (each with ``units`` and
    ``long_name``); inputs and solver diagnostics in ``attrs``.  Values at the output
    points are exact to the quadrature accuracy (~1e-13), independently of the output grid.

    Examples
    --------
    The paper's 50:50 mixture of m_H = 3 at θ = 25°, H = 25: the heavy particles gather at
    the base, the surface is all light, and the heavy inventory is f_T (eq. 4.2):

    >>> from analysis.continuum import predict
    >>> ds = predict(25.0, 3.0, 0.5, 25.0, n_points=201)
    >>> round(ds.attrs["heavy_fraction_base"], 3), ds.attrs["heavy_fraction_surface"]
    (0.993, 0.0)
    >>> round(float(ds.attrs["surface_velocity"]), 2)  # (g d)^½, from the table-2 rheology
    8.23
    >>> ds.attrs["inventory_error"] < 1e-10
    True
    """
    m, fT, H, b = check_inputs(mass_ratio, heavy_fraction, height, b)
    rh, fc, c_val, c_desc, beta1 = steady_parameters(theta_deg, m, b, c, rheology)
    yy = _output_grid(H, n_points, y)
    eta = np.clip(1.0 - yy / H, 0.0, 1.0)
    eta[yy >= H] = 0.0
    eta[yy <= 0.0] = 1.0
    phi, inertial = fc.packing_fraction, fc.inertial_number
    rhoT = 1.0 + (m - 1.0) * fT

    diag: dict[str, float | int | str] = {}
    notes = []
    if m == 1.0 or fT == 0.0 or fT == 1.0:
        f = np.full_like(yy, fT)
        u = eta.copy()
        W = (2.0 / 3.0) * (1.0 - eta**1.5) / math.sqrt(rhoT)
        diag.update(
            solver="closed form (uniform composition)",
            solver_newton_iterations=0,
            solver_residual_evaluations=0,
            inventory_error=0.0,
            quadrature_identity_error=0.0,
            log_alpha=(math.log(fT / (1 - fT)) if 0 < fT < 1 else (math.inf if fT == 1 else -math.inf)),
            surface_exponent=0.0,
        )
        notes.append(
            "uniform composition: "
            + ("m_H = 1, no segregation" if m == 1.0 else f"single species (f_T = {fT:g})")
        )
    else:
        swap = m < 1.0
        mc, fc_T = (1.0 / m, 1.0 - fT) if swap else (m, fT)
        beta = (mc - 1.0) * beta1
        core = SteadyCore(mc, fc_T, beta, panel_width=panel_width, gauss_points=gauss_points)
        L, u, Wc = core.evaluate(eta)
        if swap:
            f = expit(-L)
            W = Wc / math.sqrt(m)
            notes.append(
                "mass_ratio < 1: the 'heavy' species is the lighter one and rises; solved "
                "with the species (and mass unit) swapped"
            )
        else:
            f = expit(L)
            W = Wc
        diag.update(
            solver=(
                "exact reduction G(L) - G(L0) = beta ln(M/M0), G(L) = L + (m-1) ln(1+e^L); "
                "composite Gauss-Legendre quadrature in the logit; safeguarded Newton "
                "for the base logit ln(alpha) on the inventory (4.4)"
            ),
            solver_newton_iterations=int(core.newton_iterations),
            solver_residual_evaluations=int(core.n_residual_evals),
            solver_final_residual=float(core.residual),
            solver_quadrature_panels=int(len(core.panels.bp) - 1),
            solver_panel_width=float(panel_width),
            solver_gauss_points=int(gauss_points),
            inventory_error=float(abs(core.inventory - fc_T)),
            quadrature_identity_error=float(abs(core.quadrature_identity_error)),
            log_alpha=float(-core.L0 if swap else core.L0),
            surface_exponent=float(beta),
        )

    rho_hat = 1.0 + (m - 1.0) * f
    M0 = phi * H * rhoT / V
    M = M0 * u
    tau = -fc.sin * M
    P = fc.pressure_factor * M
    rho_mix = rho_hat / V
    gamma = inertial * np.sqrt(P / rho_mix)
    vel = inertial * math.sqrt(fc.pressure_factor * V * M0) * H * W
    visc = fc.mu * np.sqrt(P * rho_mix) / inertial
    diff = b * gamma
    temp = b * c_val * math.pi * np.abs(tau)

    if yy.size >= 3 and yy[0] == 0.0 and yy[-1] == H:
        inv_grid = float(simpson(f, x=yy) / H)
        diag["inventory_error_output_grid"] = float(abs(inv_grid - fT))
    rng = flowing_range(rh)
    if fc.dilute:
        dil = (
            f"dilute: I = {inertial:.4g} >= 1 so phi = {phi:.4g} <= phi_min = {rh.phi_min:g} "
            f"(theta >= {rng['theta_dilute']:.3f} deg); the linear phi(I) of (3.34) is "
            "extrapolated beyond the dense regime it was fitted to"
        )
        regime = "dilute (I >= 1)"
    else:
        dil = ""
        regime = "dense (I < 1)"

    data = {
        "heavy_fraction": f,
        "packing_fraction": np.full_like(yy, phi),
        "inertial_number": np.full_like(yy, inertial),
        "shear_stress": tau,
        "pressure": P,
        "shear_rate": gamma,
        "velocity_x": vel,
        "viscosity": visc,
        "diffusivity": diff,
        "effective_temperature": temp,
        "mass_above": M,
    }
    ds = xr.Dataset(
        {k: ("y", v, {"comment": f"model: {_EQUATION[k]}"}) for k, v in data.items()},
        coords={"y": ("y", yy)},
    )
    attrs: dict[str, float | int | str] = {
        "title": "Continuum prediction of steady density segregation in an inclined chute flow",
        "model": "Tripathi & Khakhar (2013) J. Fluid Mech. 717, eqs 3.32-3.43, 4.2-4.4 (table 5)",
        **case_attributes(fc, m, fT, H, b, c_val, c_desc, rh),
        "particle_volume": V,
        "friction_coefficient_mu": fc.mu,
        "inertial_number_value": inertial,
        "packing_fraction_value": phi,
        "pressure_factor": fc.pressure_factor,
        "theta_min_deg": rng["theta_min"],
        "theta_max_deg": rng["theta_max"],
        "regime": regime,
        "dilute_warning": dil,
        "heavy_fraction_base": float(f[0]) if yy[0] == 0.0 else float("nan"),
        "heavy_fraction_surface": float(f[-1]) if yy[-1] == H else float("nan"),
        "surface_velocity": float(vel[-1]) if yy[-1] == H else float("nan"),
        "n_points": int(yy.size),
        "notes": "; ".join(notes),
    }
    if math.isfinite(rng["theta_dilute"]):
        attrs["theta_dilute_deg"] = rng["theta_dilute"]
    attrs.update(diag)  # log_alpha is ±inf (a float, valid in NetCDF) for f_T = 0 or 1
    ds.attrs.update(attrs)
    return describe(ds)
