"""Tracer cases pooled over independent scenes, and the test for a bend of eq. (3.28) (§4.1).

Eq. (3.28) says that the net force on a tracer is balanced by Stokes drag,

    (m_H − 1) cos θ = c π η v,

a line through the origin in the plane (η v, (m_H − 1) cos θ) whose slope c π does not depend
on the tracer's mass.  The heavy tracers (m_H = 20, the best resolved) set the line; a light
mass ratio m then has the predicted η v_line = η v_heavy · F_m / F_heavy (F = (m_H − 1) cos θ)
and its *excess* over the line is

    Δ = η v_m − η v_line,    σ_Δ² = σ_m² + (F_m / F_heavy)² σ_heavy².

A bend (c depending on m_H) is *present* at Δ / σ_Δ standard errors; a bend of a given size
Δ₀ (e.g. the one a smaller sample first showed) is *excluded* at (Δ₀ − Δ) / σ_Δ.

Pooling.  Each scene's tracer case (:func:`analysis.fits.drag.tracer_case_point`) is the mean
of its n runs (one η v per run) with the standard error σ of that mean.  Scenes on different
seeds (their own base flow and trajectory) are independent samples of the same flow, so the
pooled value is the run-weighted mean x = Σ nᵢ xᵢ / Σ nᵢ — the mean of all runs — with
σ_x = (Σ nᵢ² σᵢ²)^½ / Σ nᵢ.  That the seeds sample one flow is checked, not assumed: the
scatter of the scenes' means about x, χ² = Σ (xᵢ − x)² / σᵢ², is reported with its degrees of
freedom.
"""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

#: a statement at this many standard errors is a confirmation or a refutation (issue 33)
DECISIVE_SIGMA = 5.0


def used_points(drag: xr.Dataset) -> list[dict]:
    """The used tracer cases of a ``fits/drag.nc`` as dicts (θ, m_H, y0, runs, F, η v ± σ)."""
    points = []
    # the case's own flow state while recorded (analysis.fits.tracer_flow; fits before
    # 2026-12-24 did not record it)
    status = (drag["flow_ordering_status"].values if "flow_ordering_status" in drag
              else np.full(drag.sizes["tracer_case"], "not_measured"))
    after = (drag["runs_after_ordering"].values if "runs_after_ordering" in drag
             else np.zeros(drag.sizes["tracer_case"]))
    for i, case in enumerate(drag["tracer_case"].values):
        if not bool(drag["used"].values[i]):
            continue
        points.append({
            "case": str(case), "theta_deg": float(drag["theta_deg"].values[i]),
            "mass_ratio": float(drag["mass_ratio"].values[i]),
            "tracer_height": float(drag["tracer_height"].values[i]),
            "n_runs": int(drag["n_runs"].values[i]),
            "net_force": float(drag["net_force"].values[i]),
            "eta_v": float(drag["viscosity_times_velocity"].values[i]),
            "eta_v_stderr": float(drag["viscosity_times_velocity_stderr"].values[i]),
            "flow_ordering_status": str(status[i]), "runs_after_ordering": int(after[i]),
        })
    return points


def pool(points: list[dict]) -> dict:
    """Run-weighted mean of independent tracer cases of one (θ, m_H, y0) with its error and
    the χ² of the cases about it (degrees of freedom: cases − 1)."""
    if not points:
        raise ValueError("pool: no tracer case to pool")
    keys = {(p["theta_deg"], p["mass_ratio"], p["tracer_height"]) for p in points}
    if len(keys) > 1:
        raise ValueError(f"pool: cases of different (theta, m_H, y0) {sorted(keys)}")
    n = np.array([p["n_runs"] for p in points], dtype=float)
    x = np.array([p["eta_v"] for p in points])
    s = np.array([p["eta_v_stderr"] for p in points])
    if np.any(n < 2) or not np.all(np.isfinite(s)) or np.any(s <= 0):
        raise ValueError("pool: every case needs at least two runs and a finite error")
    mean = float(np.sum(n * x) / n.sum())
    stderr = float(math.sqrt(np.sum(n**2 * s**2)) / n.sum())
    theta, mass_ratio, height = keys.pop()
    return {"theta_deg": theta, "mass_ratio": mass_ratio, "tracer_height": height,
            "n_runs": int(n.sum()), "n_cases": len(points), "net_force": points[0]["net_force"],
            "eta_v": mean, "eta_v_stderr": stderr,
            "chi2": float(np.sum((x - mean) ** 2 / s**2)), "dof": len(points) - 1}


def line_excess(light: dict, heavy: dict) -> dict:
    """Excess Δ ± σ_Δ of the ``light`` tracers' η v over the line through the origin that the
    ``heavy`` tracers set (same θ and y0), and c of each from eq. (3.28)."""
    if (light["theta_deg"], light["tracer_height"]) != (heavy["theta_deg"], heavy["tracer_height"]):
        raise ValueError("line_excess: the light and heavy tracers must share theta and y0")
    ratio = light["net_force"] / heavy["net_force"]
    line = heavy["eta_v"] * ratio
    line_err = heavy["eta_v_stderr"] * ratio
    excess = light["eta_v"] - line
    excess_err = math.hypot(light["eta_v_stderr"], line_err)

    def drag_coefficient(p):
        c = p["net_force"] / (math.pi * p["eta_v"])
        return c, c * p["eta_v_stderr"] / abs(p["eta_v"])

    c_light, c_light_err = drag_coefficient(light)
    c_heavy, c_heavy_err = drag_coefficient(heavy)
    return {"line": line, "line_stderr": line_err, "excess": excess, "excess_stderr": excess_err,
            "excess_sigma": excess / excess_err,
            "c_light": c_light, "c_light_stderr": c_light_err,
            "c_heavy": c_heavy, "c_heavy_stderr": c_heavy_err}


def bend_verdict(excess: float, excess_err: float, hypothesised: float,
                 decisive: float = DECISIVE_SIGMA) -> dict:
    """Is a bend present, and is one of size ``hypothesised`` excluded?  ``present_sigma`` =
    Δ/σ, ``excluded_sigma`` = (Δ₀ − Δ)/σ; the verdict is ``confirmed`` (present ≥ decisive),
    ``refuted`` (excluded ≥ decisive), else ``neither``, with the runs that a decisive answer
    would take if the excess stayed as measured (errors fall as 1/√runs)."""
    present = excess / excess_err
    excluded = (hypothesised - excess) / excess_err
    if present >= decisive:
        verdict = "confirmed"
    elif excluded >= decisive:
        verdict = "refuted"
    else:
        verdict = "neither"
    best = max(present, excluded)
    factor = (decisive / best) ** 2 if best > 0 else math.inf
    return {"present_sigma": present, "excluded_sigma": excluded, "verdict": verdict,
            "runs_factor_for_decisive": factor}
