"""Exact-quadrature solver for the steady segregation profile, (4.2)-(4.4) of the paper.

Reduction used here (all dimensionless, m = m_H > 1 after an optional species swap):

* μ, I, φ are constants (3.40, 3.41, 3.34), so with M(y) = ∫_y^H φ ρ_mix dy (mass above y)
  τ_xy = −sinθ M (3.32) and k(y) of (4.2) is k = κ / M with κ = (m − 1)/(b c π tanθ).
* Let L = ln[f/(1 − f)] (logit).  (4.2) reads dL/dy = −κ/M, and dM/dy = −φ ρ̂(f)/V with
  ρ̂ = 1 + (m − 1) f, so dL/d ln M = β/ρ̂ with β = κ V/φ.  This is separable:

      G(L) − G(L0) = β ln(M/M0),     G(L) = L + (m − 1) ln(1 + e^L),      (*)

  where L0 = ln α is the logit at the base (α of (4.3)) and M0 = φ H (1 + (m − 1) f_T)/V is
  fixed by the inventory (4.4), since ∫_0^H φ ρ_mix dy = φ H (1 + (m − 1) f_T)/V.
* With u = M/M0 = exp{[G(L) − G(L0)]/β} and δ = L − L0 ≤ 0 as the variable, the depth below
  the surface, the heavy inventory and the velocity follow from quadratures of explicit
  functions of δ:

      (H − y)/H = (ρ̂_T/β) ∫_{−∞}^{δ} u dδ',      ρ̂_T = 1 + (m − 1) f_T
      f_T       = (ρ̂_T/β) ∫_{−∞}^{0} σ(L0 + δ) u dδ                     (inventory, 4.4)
      v_x ∝ ∫ sqrt(u/ρ̂) dy   (3.42, 3.43)

  The inventory condition is one monotone scalar equation for L0, written as
  ln ∫σu − ln ∫(1 − σ)u = logit f_T (nearly linear in L0 for f_T → 0 and → 1) and solved by
  safeguarded Newton with the exact derivative (typically 3-8 evaluations).  H drops out:
  f depends on y/H only.
* Quadrature: composite Gauss–Legendre (8 points by default) on panels whose breakpoints
  resolve both the logit (|ΔL| ≤ w for |L| ≤ 40) and the exponent (|Δ ln u| ≤ w down to
  ln u = −60), w = ``panel_width`` (1 by default, ~1e-15); for L < −40 (f < 4e-18) the
  integrands are pure exponentials and are integrated exactly (this is the free-surface
  asymptote f ∝ (H − y)^β, where k = κ/M diverges but f → 0).  Output heights are mapped
  to the logit by Newton on the degree-7 panel interpolant of the depth integral, polished
  by one exact Newton step.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
from scipy.special import expit, logit

_L_TAIL = -40.0  # below this logit, f < 4.3e-18: integrands are pure exponentials
_Z_MIN = -60.0  # ln(M/M0) below which panels need not resolve the exponent


def _dsoftplus(L0: float, d: np.ndarray) -> np.ndarray:
    """softplus(L0 + d) − softplus(L0) for d ≤ 0, accurate for tiny |d| and huge |L0|."""
    d = np.asarray(d, dtype=float)
    if L0 <= 0.0:
        return np.log1p(expit(L0) * np.expm1(d))
    L = L0 + d
    out = np.empty_like(d)
    hi = L >= 0.0
    if np.any(hi):
        dh = d[hi]
        small = -dh < 30.0
        arg = np.where(
            small,
            expit(-L0) * np.expm1(np.minimum(-dh, 30.0)),
            np.exp(-L[hi]) / (1.0 + math.exp(-L0)) - expit(-L0),
        )
        out[hi] = dh + np.log1p(arg)
    lo = ~hi
    if np.any(lo):
        sp0 = L0 + math.log1p(0.5 * math.expm1(-L0))  # softplus(L0) − softplus(0)
        out[lo] = np.log1p(0.5 * np.expm1(L[lo])) - sp0
    return out


@functools.lru_cache(maxsize=8)
def _gauss(n: int):
    """Gauss–Legendre nodes/weights on [−1, 1] and the node-values -> Legendre-coefficients
    matrix of the degree n − 1 interpolant."""
    x, w = np.polynomial.legendre.leggauss(n)
    return x, w, np.linalg.inv(np.polynomial.legendre.legvander(x, n - 1))


@dataclass
class _Panels:
    """Composite Gauss–Legendre representation of the profile for one base logit L0.

    Cumulative integrals start at −∞ (the free surface); ``*cum[k]`` is the integral up to
    breakpoint ``bp[k]``.  ``*int`` hold, per panel, the Legendre coefficients (in the
    panel's local t ∈ [−1, 1]) of the antiderivative of the degree-7 interpolant of the
    integrand, so that partial-panel integrals cost one Clenshaw evaluation.
    """

    L0: float
    bp: np.ndarray
    half: np.ndarray
    Qcum: np.ndarray  # ∫ u dδ          -> depth
    Fcum: np.ndarray  # ∫ σ u dδ        -> heavy inventory
    Vcum: np.ndarray  # ∫ u^{3/2} ρ̂^{-1/2} dδ -> velocity
    Ucoef: np.ndarray  # interpolant of u, (npanel, 8)
    Qint: np.ndarray  # antiderivative coefficients, (npanel, 9)
    z_a: float


class SteadyCore:
    """Steady solution of (4.2)-(4.4) for m > 1 and 0 < f_T < 1, in the variables of (*)."""

    def __init__(
        self,
        m: float,
        f_total: float,
        beta: float,
        *,
        panel_width: float = 1.0,
        gauss_points: int = 8,
        max_iter: int = 200,
    ):
        if not (panel_width > 0 and math.isfinite(panel_width)):
            raise ValueError(f"panel_width must be > 0, got {panel_width!r}")
        if int(gauss_points) != gauss_points or not 2 <= gauss_points <= 64:
            raise ValueError(f"gauss_points must be an integer in [2, 64], got {gauss_points!r}")
        self._DL = self._DZ = float(panel_width)
        self._X, self._W, self._VINV = _gauss(int(gauss_points))
        if not (m > 1.0 and 0.0 < f_total < 1.0 and beta > 0.0 and math.isfinite(beta)):
            raise ValueError("SteadyCore needs m > 1, 0 < f_T < 1 and finite beta > 0")
        self.m = float(m)
        self.fT = float(f_total)
        self.beta = float(beta)
        self.rhoT = 1.0 + (self.m - 1.0) * self.fT
        self.n_residual_evals = 0
        self.L0, self.newton_iterations, self.residual = self._solve_L0(max_iter)
        self.panels = self._build(self.L0, full=True)
        P = self.panels
        self.Q_tot = float(P.Qcum[-1])
        self.inventory = float(P.Fcum[-1] / self.Q_tot)
        # identity ∫ u G'/β dδ = 1  <=>  Q + (m − 1) F = β : pure quadrature check
        self.quadrature_identity_error = float(
            (self.Q_tot + (self.m - 1.0) * P.Fcum[-1]) / self.beta - 1.0
        )
        self.height_closure = float(self.Q_tot * self.rhoT / self.beta - 1.0)

    # ----- pieces of (*) -------------------------------------------------------------
    def _z(self, L0: float, d: np.ndarray) -> np.ndarray:
        """ln u = [G(L0 + δ) − G(L0)]/β."""
        return (d + (self.m - 1.0) * _dsoftplus(L0, d)) / self.beta

    def _breakpoints(self, L0: float) -> tuple[np.ndarray, float]:
        """Panel breakpoints in δ: every unit of logit for |L| ≤ 40, plus points where ln u
        crosses multiples of −Δz (down to −60), placed by interpolating δ(ln u) between the
        logit breakpoints (ln u is monotone and smooth there, and breakpoints need not be
        exact).  Above L = 40 ln u is linear in δ, so interpolation is exact there."""
        L_a = min(_L_TAIL, L0 - 1.0)
        k_lo = math.floor(max(L_a, _L_TAIL) / self._DL) + 1
        k_hi = math.ceil(min(L0, -_L_TAIL) / self._DL) - 1
        Lk = np.arange(k_lo, k_hi + 1, dtype=float) * self._DL if k_hi >= k_lo else np.empty(0)
        d = np.concatenate([[L_a - L0], Lk - L0, [0.0]])
        z = self._z(L0, d)
        z_a = float(z[0])
        nz = int(math.ceil(-max(z_a, _Z_MIN) / self._DZ)) - 1
        if nz > 0:
            zs = -self._DZ * np.arange(nz, 0, -1, dtype=float)
            d = np.concatenate([d, np.interp(zs, z, d)])
        bp = np.unique(d)
        keep = np.concatenate([[True], np.diff(bp) > 1e-13 * (1.0 + np.abs(bp[1:]))])
        bp = bp[keep]
        bp[-1] = 0.0
        return bp, z_a

    def _build(self, L0: float, full: bool = False):
        m, beta = self.m, self.beta
        bp, z_a = self._breakpoints(L0)
        a, b = bp[:-1], bp[1:]
        half = 0.5 * (b - a)
        nodes = (0.5 * (a + b))[:, None] + half[:, None] * self._X[None, :]
        w = half[:, None] * self._W[None, :]
        u = np.exp(self._z(L0, nodes.ravel())).reshape(nodes.shape)
        Ln = L0 + nodes
        s = expit(Ln)
        sl = expit(-Ln)
        L_a = L0 + bp[0]
        u_a = math.exp(z_a)
        s_a = float(expit(L_a))
        Tu = beta * u_a
        Tf = s_a * u_a * beta / (beta + 1.0)
        if not full:
            F = Tf + float(np.sum(w * s * u))
            FL = (Tu - Tf) + float(np.sum(w * sl * u))
            return F, FL
        rho = 1.0 + (m - 1.0) * s
        Tv = (2.0 * beta / 3.0) * u_a**1.5 / math.sqrt(1.0 + (m - 1.0) * s_a)
        out = []
        for vals, tail in ((u, Tu), (s * u, Tf), (u**1.5 / np.sqrt(rho), Tv)):
            c = np.empty(len(bp))
            c[0] = tail
            c[1:] = tail + np.cumsum(np.sum(w * vals, axis=1))
            out.append(c)
        Ucoef = u @ self._VINV.T
        Qint = np.polynomial.legendre.legint(Ucoef, lbnd=-1.0, axis=1)
        return _Panels(L0, bp, half, out[0], out[1], out[2], Ucoef, Qint, z_a)

    def _residual(self, L0: float) -> tuple[float, float]:
        """R = logit(normalised heavy inventory) − logit(f_T) = ln F − ln F_L − logit f_T with
        F = ∫ σ u dδ, F_L = ∫ (1 − σ) u dδ; dR/dL0 = σ0/F − (1 − σ0)/F_L exactly (from
        d/dL0 ∫_{−∞}^{L0} g(L) e^{(G(L) − G(L0))/β} dL = g(L0) − G'(L0)/β × integral).
        R is close to linear in L0 for both f_T → 0 and f_T → 1."""
        self.n_residual_evals += 1
        F, FL = self._build(L0)
        s0 = float(expit(L0))
        R = math.log(F) - math.log(FL) - self._logit_fT
        dR = s0 / F - (1.0 - s0) / FL
        return R, dR

    def _solve_L0(self, max_iter: int) -> tuple[float, int, float]:
        self._logit_fT = float(logit(self.fT))
        x0 = self._logit_fT  # f(0) >= f_T, so R(x0) <= 0
        x, lo, hi = x0, -math.inf, math.inf
        R = math.nan
        for it in range(1, max_iter + 1):
            R, dR = self._residual(x)
            if R < 0:
                lo = x
            else:
                hi = x
            if abs(R) <= 1e-14:
                return x, it, R
            xn = x - R / dR if dR > 0 else math.nan
            if not (lo < xn < hi):
                if math.isfinite(hi) and math.isfinite(lo):
                    xn = 0.5 * (lo + hi)
                elif math.isfinite(lo):
                    xn = x + max(4.0, 2.0 * abs(x - x0))
                else:
                    xn = x - max(4.0, 2.0 * abs(x - x0))
            if abs(xn - x) <= 1e-15 * (1.0 + abs(x)):
                return xn, it, R
            x = xn
        raise RuntimeError(
            f"steady solver: base logit did not converge in {max_iter} iterations "
            f"(last residual {R:.3e})"
        )

    # ----- evaluation at depths -------------------------------------------------------
    def evaluate(self, eta: np.ndarray, newton_iter: int = 8):
        """At normalised depths η = (H − y)/H ∈ [0, 1] return (L, u, W): L the logit of f,
        u = M/M0 and W = (1/H) ∫_0^y sqrt(u/ρ̂) dy (ρ̂ = 1 + (m − 1) f)."""
        P = self.panels
        m, beta, L0 = self.m, self.beta, self.L0
        legval = np.polynomial.legendre.legval
        eta = np.asarray(eta, dtype=float)
        q = eta * self.Q_tot
        d = np.empty_like(q)
        u = np.empty_like(q)
        om = np.empty_like(q)  # ∫_{−∞}^{δ} u^{3/2}/sqrt(ρ̂) dδ
        surf = q <= 0.0
        tail = (~surf) & (q <= P.Qcum[0])
        body = ~(surf | tail)
        d[surf] = -np.inf
        u[surf] = 0.0
        om[surf] = 0.0
        if np.any(tail):  # pure-exponential region below L = −40: exact inverse
            ut = q[tail] / beta
            d[tail] = P.bp[0] + beta * (np.log(ut) - P.z_a)
            u[tail] = ut
            rho = 1.0 + (m - 1.0) * expit(L0 + d[tail])
            om[tail] = (2.0 * beta / 3.0) * ut**1.5 / np.sqrt(rho)
        if np.any(body):
            qb = np.minimum(q[body], P.Qcum[-1])
            p = np.clip(np.searchsorted(P.Qcum, qb, side="right") - 1, 0, len(P.bp) - 2)
            h = P.half[p]
            rhs = (qb - P.Qcum[p]) / h  # ∫_{−1}^{t} û dt' = rhs
            span = (P.Qcum[p + 1] - P.Qcum[p]) / h
            t = np.clip(2.0 * rhs / np.where(span > 0, span, 1.0) - 1.0, -1.0, 1.0)
            Qi, Ui = P.Qint[p].T, P.Ucoef[p].T
            for _ in range(newton_iter):
                g = legval(t, Qi, tensor=False) - rhs
                gp = legval(t, Ui, tensor=False)
                tn = np.clip(t - g / np.maximum(gp, 1e-300), -1.0, 1.0)
                done = np.max(np.abs(tn - t)) < 1e-15
                t = tn
                if done:
                    break
            a = P.bp[p]
            x = np.minimum(a + h * (t + 1.0), 0.0)
            # one exact Newton correction: the degree-7 interpolant is only good to ~1e-11
            # relative, the Gauss-Legendre quadrature of the partial panel to ~1e-16
            hx = 0.5 * (x - a)
            nodes = (0.5 * (a + x))[:, None] + hx[:, None] * self._X[None, :]
            w = hx[:, None] * self._W[None, :]
            uz = np.exp(self._z(L0, nodes.ravel())).reshape(nodes.shape)
            vz = uz**1.5 / np.sqrt(1.0 + (m - 1.0) * expit(L0 + nodes))
            ux = np.exp(self._z(L0, x))
            vx = ux**1.5 / np.sqrt(1.0 + (m - 1.0) * expit(L0 + x))
            Qx = P.Qcum[p] + np.sum(w * uz, axis=1)
            dx = (Qx - qb) / np.maximum(ux, 1e-300)
            xn = np.clip(x - dx, a, P.bp[p + 1])
            om[body] = P.Vcum[p] + np.sum(w * vz, axis=1) + (xn - x) * vx
            xn = np.where(qb >= P.Qcum[-1], 0.0, np.minimum(xn, 0.0))
            d[body] = xn
            u[body] = np.exp(self._z(L0, xn))
        L = L0 + d
        W = (P.Vcum[-1] - om) / self.Q_tot
        return L, u, W
