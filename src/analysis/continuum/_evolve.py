"""Time-dependent segregation, transport equation (3.21) with fluxes (3.17) and (3.20).

Per unit number density n = φ/V (uniform, since φ is), (3.21) reads

    ∂f/∂t = −∂J/∂y,     J = j^H/n + j^D/n = −D [ ∂f/∂y + k(y) f (1 − f) ],

with D = b γ̇ (3.31) and k = (m_H − 1) cosθ / T_E = κ/M (4.2), κ = (m_H − 1)/(b c π tanθ),
both taken from the quasi-steady flow (3.32)-(3.42) of the current composition (M is the mass
above y).  Zero flux at the base and at the free surface.

Discretisation (finite volume, N cells of width Δy, unknowns = cell values):

* Face flux between cells i (below) and i+1 (above) is the exclusion-process /
  Scharfetter–Gummel form

      J = (D/Δy) [ B(K) f_i (1 − f_{i+1}) − B(−K) f_{i+1} (1 − f_i) ],   B(x) = x/(e^x − 1),

  with K = ∫ k dy between the two cell centres, integrated exactly for the piecewise-linear
  M(y) of the piecewise-constant f.  It is consistent with −D(f_y + k f(1 − f)) for K → 0,
  becomes the upwind flux −D k f_{i+1}(1 − f_i) for K ≫ 1 (any Péclet number), is monotone
  (∂J/∂f_i ≥ 0, ∂J/∂f_{i+1} ≤ 0 on [0, 1]) and vanishes exactly when
  logit f_{i+1} − logit f_i = −K: the discrete steady state is the solution of (4.2)
  sampled at the cell centres, up to the O(Δy²) error of the cell masses in M.
* Time stepping: implicit (backward) Euler, flow coefficients D, K frozen at the start of
  each step, the bilinear flux solved by Newton with a tridiagonal Jacobian
  (scipy.linalg.solve_banded), iterates projected on [0, 1].  Monotone flux + implicit Euler
  keeps 0 ≤ f ≤ 1 and is stable for any Δt; each Newton update conserves Σ f_i Δy to
  round-off (the Jacobian of a flux difference has zero column sums), so the converged step
  does too.  Should Newton fail for a huge Δt from a far-off state, the step is split in
  halves (recursively), so any Δt is accepted.
"""

from __future__ import annotations

import math
from typing import Callable, Mapping

import numpy as np
import xarray as xr
from scipy.linalg import solve_banded

from analysis.continuum._predict import case_attributes, predict, steady_parameters
from analysis.continuum._rheology import PARTICLE_VOLUME, Rheology
from analysis.continuum._validate import check_inputs, check_number
from analysis.core.paper import DIFFUSIVITY_SLOPE, DRAG_COEFFICIENT
from analysis.core.variables import describe

#: the paper's b (fig 12) and c (fig 5): the defaults of the model's coefficients
PAPER_B, PAPER_C = DIFFUSIVITY_SLOPE.value, DRAG_COEFFICIENT.value

__all__ = ["evolve"]

V = PARTICLE_VOLUME


def _bernoulli(x: np.ndarray) -> np.ndarray:
    """B(x) = x/(e^x − 1), stable for all x (B(0) = 1, B(x) → 0 for x → ∞, ≈ |x| for x → −∞)."""
    x = np.asarray(x, dtype=float)
    out = np.empty_like(x)
    small = np.abs(x) < 1e-6
    pos = (x > 0) & ~small
    neg = (x < 0) & ~small
    out[small] = 1.0 - 0.5 * x[small] + x[small] ** 2 / 12.0
    xp = x[pos]
    out[pos] = xp * np.exp(-xp) / (-np.expm1(-xp))
    out[neg] = x[neg] / np.expm1(x[neg])
    return out


def _inv_logmean(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """1/L(a, b) = ln(a/b)/(a − b) for a, b > 0 (→ 1/a for a = b)."""
    x = (a - b) / b
    small = np.abs(x) < 1e-8
    xs = np.where(small, 1.0, x)
    return np.where(small, 1.0 - 0.5 * x, np.log1p(xs) / xs) / b


class _Scheme:
    def __init__(self, fc, m, H, n, b, c_val):
        self.n = n
        self.dy = H / n
        self.m = m
        self.kappa = (m - 1.0) / (b * c_val * math.pi * fc.tan)
        self.phi = fc.packing_fraction
        self.I = fc.inertial_number
        self.cP = fc.pressure_factor
        self.b = b

    def coefficients(self, f: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Face coefficients A = D B(K)/Δy², C = D B(−K)/Δy² on the N − 1 interior faces."""
        dy, m = self.dy, self.m
        rho = 1.0 + (m - 1.0) * f
        dM = self.phi * rho * dy / V
        Mf = np.zeros(self.n + 1)
        Mf[:-1] = np.cumsum(dM[::-1])[::-1]  # Mf[k] = mass above face k
        Mc = Mf[1:] + 0.5 * dM
        Mk = Mf[1:-1]
        K = self.kappa * 0.5 * dy * (_inv_logmean(Mc[:-1], Mk) + _inv_logmean(Mk, Mc[1:]))
        rho_face = 0.5 * (rho[:-1] + rho[1:])
        D = self.b * self.I * np.sqrt(self.cP * V * Mk / rho_face)
        s = D / dy**2
        return s * _bernoulli(K), s * _bernoulli(-K)

    @staticmethod
    def residual_jacobian(f, f_old, dt, A, C):
        a, bb = f[:-1], f[1:]
        g = A * a * (1.0 - bb) - C * bb * (1.0 - a)  # flux/Δy through interior faces
        ga = A * (1.0 - bb) + C * bb
        gb = -A * a - C * (1.0 - a)
        n = f.size
        R = (f - f_old) / dt
        R[:-1] += g
        R[1:] -= g
        ab = np.zeros((3, n))
        ab[1, :] = 1.0 / dt
        ab[1, :-1] += ga
        ab[1, 1:] -= gb
        ab[0, 1:] = gb  # ∂R_i/∂f_{i+1}
        ab[2, :-1] = -ga  # ∂R_{i+1}/∂f_i
        return R, ab

    def _newton(self, f_old, dt, tol, max_newton, A, C):
        f = f_old.copy()
        for it in range(1, max_newton + 1):
            R, ab = self.residual_jacobian(f, f_old, dt, A, C)
            delta = solve_banded((1, 1), ab, -R, check_finite=False)
            f_new = f + delta
            if not np.all(np.isfinite(f_new)):
                return None, it
            if np.max(np.abs(delta)) <= tol:
                # a Newton update conserves sum(f) exactly whatever the iterate, so the
                # converged (unprojected) solution conserves the inventory to round-off
                return f_new, it
            # keep iterates in [0, 1], where the flux is monotone (globalisation)
            f = np.clip(f_new, 0.0, 1.0)
        return None, max_newton

    def step(self, f_old, dt, tol, max_newton, depth=0):
        """One backward-Euler step (or two half steps, recursively, if Newton fails)."""
        A, C = self.coefficients(f_old)
        f, its = self._newton(f_old, dt, tol, max_newton, A, C)
        if f is not None:
            return f, its, 0
        if depth >= 40:
            raise RuntimeError("evolve: Newton failed even after 40 step halvings")
        f1, i1, s1 = self.step(f_old, 0.5 * dt, tol, max_newton, depth + 1)
        f2, i2, s2 = self.step(f1, 0.5 * dt, tol, max_newton, depth + 1)
        return f2, its + i1 + i2, 1 + s1 + s2


def _initial_profile(initial, n, fT, H):
    dy = H / n
    if isinstance(initial, str):
        faces = np.linspace(0.0, H, n + 1)
        if initial == "heavy_on_top":
            y_int = H * (1.0 - fT)
            f0 = np.clip((faces[1:] - y_int) / dy, 0.0, 1.0)
        elif initial == "heavy_on_bottom":
            y_int = H * fT
            f0 = np.clip((y_int - faces[:-1]) / dy, 0.0, 1.0)
        elif initial == "uniform":
            f0 = np.full(n, fT)
        else:
            raise ValueError(
                "initial must be 'heavy_on_top', 'heavy_on_bottom', 'uniform' or an array, "
                f"got {initial!r}"
            )
        return f0
    f0 = np.array(initial, dtype=float)
    if f0.shape != (n,):
        raise ValueError(f"initial array must have shape (n_cells,) = ({n},), got {f0.shape}")
    if not np.all(np.isfinite(f0)) or np.any(f0 < 0.0) or np.any(f0 > 1.0):
        raise ValueError("initial array values must be finite and lie in [0, 1]")
    if abs(f0.mean() - fT) > 1e-6:
        raise ValueError(
            f"initial array has mean {f0.mean():.8g} but heavy_fraction is {fT:.8g}; "
            "they must agree (to 1e-6)"
        )
    return f0


def _auto_cells(theta_deg, m, fT, H, b, c, rh) -> int:
    if m == 1.0 or fT in (0.0, 1.0):
        return 200
    ds = predict(theta_deg, m, fT, H, b=b, c=c, rheology=rh, n_points=2001)
    f = ds["heavy_fraction"].values
    M = ds["mass_above"].values
    tan = math.tan(math.radians(float(ds.attrs["theta_deg"])))
    kappa = abs(m - 1.0) / (b * float(ds.attrs["c"]) * math.pi * tan)
    mask = (f * (1.0 - f) > 1e-4) & (M > 0)
    k_mix = float(np.max(kappa / M[mask])) if np.any(mask) else 0.0
    return int(min(4000, max(200, math.ceil(H * k_mix))))


def evolve(
    theta_deg: float,
    mass_ratio: float,
    heavy_fraction: float,
    height: float,
    t_end: float,
    initial: str | np.ndarray = "heavy_on_top",
    *,
    b: float = PAPER_B,
    c: float | Callable[[float], float] = PAPER_C,
    rheology: Rheology | Mapping[str, float] | None = None,
    n_cells: int | str = "auto",
    dt: float | str = "auto",
    n_output: int = 101,
    times: np.ndarray | None = None,
    newton_tol: float = 1e-13,
    max_newton: int = 25,
) -> xr.Dataset:
    """Integrate (3.21) from an initial composition to ``t_end`` (units (d/g)^0.5).

    Parameters are those of :func:`predict` plus:

    t_end : final time.
    initial : ``"heavy_on_top"`` (f = 1 in the upper f_T H of the layer, 0 below, the
        interface cell partially filled so the inventory is exactly f_T),
        ``"heavy_on_bottom"``, ``"uniform"`` (f = f_T), or an array of n_cells cell values in
        [0, 1] whose mean equals heavy_fraction (to 1e-6).
    n_cells : number of finite volumes (cell centres are the ``y`` coordinate), or
        ``"auto"`` (default): the length of an ``initial`` array, else
        max(200, ceil(H k_mix)) capped at 4000, k_mix being the largest |k| = |κ|/M of the
        steady profile where f(1 − f) > 1e-4, so that the logit changes by at most ~1 per
        cell across the mixed zone.  The long-time limit then differs from :func:`predict`
        by ≲ 4e-4 (second order in Δy: 5e-6 for m_H = 3, 3.6e-4 for m_H = 20 at 200 cells).
    dt : time step, or ``"auto"``: Δt = T_ref/400 with T_ref = min(H/w, H²/D) from the
        segregation velocity w = D k and diffusivity D of the uniform mixture at mid-depth
        (reduced to hit output times exactly).  Any Δt is stable.
    n_output : number of equally spaced output times in [0, t_end] (ignored if ``times``).
    times : explicit increasing output times in [0, t_end].

    Returns
    -------
    xarray.Dataset with coordinates ``time`` and ``y``; ``heavy_fraction(time, y)``,
    ``steady_heavy_fraction(y)`` (= :func:`predict` at the cell centres),
    ``distance_to_steady(time)``, ``heavy_inventory(time)`` and the scalar
    ``time_to_95_percent`` (also in attrs, with the inventory error and solver counts).

    Definition: the distance to the steady profile is E(t) = (1/H) ∫ |f(y, t) − f_ss(y)| dy
    (evaluated after every time step as Σ|f_i − f_ss,i| Δy/H), and ``time_to_95_percent``
    is the first time at which E(t) ≤ 0.05 E(0), linearly interpolated between the two time
    steps that bracket the crossing (NaN, with ``t95_reached = "no"``, if not reached by
    t_end; 0 if E(0) = 0).

    Examples
    --------
    The paper's start, heavy on top, of its 50:50 m_H = 3 mixture at θ = 25°, H = 25: the
    distance to the steady profile falls monotonically, the heavy inventory is conserved,
    and 3000 (d/g)^½ are not enough to come within 5 % of steady (§2: "~3000"):

    >>> import numpy as np
    >>> from analysis.continuum import evolve
    >>> ev = evolve(25.0, 3.0, 0.5, 25.0, t_end=3000.0, n_output=4)
    >>> np.round(ev["distance_to_steady"].values, 2)
    array([0.92, 0.63, 0.44, 0.28])
    >>> bool(np.allclose(ev["heavy_inventory"].values, 0.5))
    True
    >>> ev.attrs["t95_reached"]
    'no'
    """
    m, fT, H, b = check_inputs(mass_ratio, heavy_fraction, height, b)
    t_end = check_number("t_end", t_end)
    if t_end <= 0:
        raise ValueError(f"t_end must be > 0, got {t_end!r}")
    rh, fc, c_val, c_desc, _ = steady_parameters(theta_deg, m, b, c, rheology)
    if isinstance(n_cells, str):
        if n_cells != "auto":
            raise ValueError(f"n_cells must be an integer >= 3 or 'auto', got {n_cells!r}")
        n = int(np.size(initial)) if not isinstance(initial, str) else _auto_cells(
            theta_deg, m, fT, H, b, c, rh
        )
        n_desc = "auto"
    else:
        if isinstance(n_cells, bool) or int(n_cells) != n_cells or n_cells < 3:
            raise ValueError(f"n_cells must be an integer >= 3 or 'auto', got {n_cells!r}")
        n = int(n_cells)
        n_desc = "user"
    if n < 3:
        raise ValueError(f"n_cells must be >= 3, got {n}")
    f0 = _initial_profile(initial, n, fT, H)
    dy = H / n
    yc = (np.arange(n) + 0.5) * dy

    if times is not None:
        tout = np.asarray(times, dtype=float)
        if tout.ndim != 1 or tout.size < 1 or not np.all(np.isfinite(tout)):
            raise ValueError("times must be a non-empty 1-D array of finite times")
        if np.any(tout < 0) or np.any(tout > t_end) or np.any(np.diff(tout) <= 0):
            raise ValueError("times must be strictly increasing and lie in [0, t_end]")
    else:
        if isinstance(n_output, bool) or int(n_output) != n_output or n_output < 2:
            raise ValueError(f"n_output must be an integer >= 2, got {n_output!r}")
        tout = np.linspace(0.0, t_end, int(n_output))

    scheme = _Scheme(fc, m, H, n, b, c_val)
    if isinstance(dt, str):
        if dt != "auto":
            raise ValueError(f"dt must be a positive number or 'auto', got {dt!r}")
        rhoT = 1.0 + (m - 1.0) * fT
        M_mid = fc.packing_fraction * rhoT * 0.5 * H / V
        D_mid = b * fc.inertial_number * math.sqrt(fc.pressure_factor * V * M_mid / rhoT)
        t_ref = H * H / D_mid
        if m != 1.0:
            w_mid = D_mid * abs(scheme.kappa) / M_mid
            t_ref = min(t_ref, H / w_mid)
        dt_val = t_ref / 400.0
        dt_desc = f"auto (T_ref/400, T_ref = {t_ref:.6g})"
    else:
        dt_val = check_number("dt", dt)
        if dt_val <= 0:
            raise ValueError(f"dt must be > 0, got {dt_val!r}")
        dt_desc = "user"

    f_ss = predict(theta_deg, m, fT, H, b=b, c=c, rheology=rh, y=yc)["heavy_fraction"].values
    inv0 = float(np.sum(f0) * dy / H)

    def distance(f):
        return float(np.sum(np.abs(f - f_ss)) * dy / H)

    E0 = distance(f0)
    t95 = 0.0 if E0 == 0.0 else math.nan
    target = 0.05 * E0

    snaps = np.empty((tout.size, n))
    dist_out = np.empty(tout.size)
    inv_out = np.empty(tout.size)
    f = f0.copy()
    t = 0.0
    E_prev = E0
    n_steps = newton_total = newton_max = n_split = 0
    max_inv_err = 0.0
    dt_used_max = 0.0
    for j, t_next in enumerate(tout):
        span = t_next - t
        if span > 0:
            nsub = max(1, int(math.ceil(span / dt_val - 1e-9)))
            h = span / nsub
            dt_used_max = max(dt_used_max, h)
            for _ in range(nsub):
                f, its, nsplit = scheme.step(f, h, newton_tol, max_newton)
                n_steps += 1
                n_split += nsplit
                newton_total += its
                newton_max = max(newton_max, its)
                E = distance(f)
                if math.isnan(t95) and E <= target:
                    t95 = t + h * (E_prev - target) / (E_prev - E) if E_prev > E else t + h
                E_prev = E
                t = t + h
                max_inv_err = max(max_inv_err, abs(float(np.sum(f) * dy / H) - inv0))
            t = float(t_next)
        snaps[j] = f
        dist_out[j] = distance(f)
        inv_out[j] = float(np.sum(f) * dy / H)

    final_vs_predict = float(np.max(np.abs(f - f_ss)))
    ds = xr.Dataset(
        {
            "heavy_fraction": (
                ("time", "y"),
                snaps,
                {"comment": "finite-volume cell values"},
            ),
            "steady_heavy_fraction": ("y", f_ss),
            "distance_to_steady": ("time", dist_out),
            "heavy_inventory": ("time", inv_out),
            "time_to_95_percent": ((), t95),
        },
        coords={
            "time": ("time", tout),
            "y": ("y", yc, {"comment": "cell centres"}),
        },
    )
    ds.attrs.update(
        {
            "title": "Time-dependent density segregation, transport equation (3.21)",
            "model": "Tripathi & Khakhar (2013) eqs 3.17, 3.20, 3.21 with D = b*shear_rate and "
            "T_E = b c pi |tau_xy| from the quasi-steady flow (3.32)-(3.42)",
            **case_attributes(fc, m, fT, H, b, c_val, c_desc, rh),
            "initial": initial if isinstance(initial, str) else "array",
            "n_cells": n,
            "n_cells_mode": n_desc,
            "dt": float(dt_used_max if n_steps else dt_val),
            "dt_requested": float(dt_val),
            "dt_mode": dt_desc,
            "t_end": float(t_end),
            "n_steps": int(n_steps),
            "newton_iterations_total": int(newton_total),
            "newton_iterations_max": int(newton_max),
            "step_halvings": int(n_split),
            "scheme": "finite volume, exclusion-process/Scharfetter-Gummel flux, backward Euler, "
            "Newton with tridiagonal Jacobian, flow coefficients lagged one step",
            "inventory_error": float(max_inv_err),
            "initial_distance_to_steady": E0,
            "time_to_95_percent": float(t95),
            "t95_definition": "first t with (1/H) int |f - f_ss| dy <= 0.05 (1/H) int |f0 - f_ss| dy, "
            "f_ss = predict() at the cell centres; linear interpolation between time steps",
            "t95_reached": "yes" if math.isfinite(t95) else "no",
            "final_max_abs_difference_to_predict": final_vs_predict,
            "regime": "dilute (I >= 1)" if fc.dilute else "dense (I < 1)",
        }
    )
    return describe(ds)
