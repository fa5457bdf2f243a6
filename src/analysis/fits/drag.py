"""Drag on a sinking heavy tracer: the Stokes-law coefficient c (§3.1, §4.1, figs 4–5).

A tracer of mass m_H sinking at velocity v in a flowing layer of light particles of viscosity
η feels the net gravity-minus-buoyancy force (m_H − 1) cosθ (3.26), balanced by the modified
Stokes drag cπηv (3.27):

    (m_H − 1) cos θ = c π η v                                                     (3.28)

Per tracer case (θ, m_H, y0) the sinking velocity of each tracer is v_i = −Δy_i / t_record
(``tracers.nc``), its mean height during the recording ȳ_i = (y_start + y_end)/2, and η(ȳ_i),
φ(ȳ_i) are interpolated from the steady base flow at the same θ (``viscosity``,
``packing_fraction`` of the base case's fields).  The point of the case is x = ⟨η v⟩, its
error the scatter of the run means (one run = one independent tracer selection) over
√(number of runs).

Per inclination, the points (x, (m_H − 1) cosθ) of all its tracer cases lie on a line through
the origin of slope cπ (fig 4).  The error is in x, so x = k (m_H − 1) cosθ is fitted
(:func:`analysis.fits.regression.fit_proportional`) and cπ = 1/k.  The error of c (and of the
c(φ) fit below) is the delete-one-run jackknife of the whole fit (:mod:`analysis.fits.resampling`;
with one run, the fit's own error σ_cπ = σ_k / k²).  The packing
fraction of the inclination is the mean of φ(ȳ) over its cases.  Then c(φ) = c0 + c1 φ is a
weighted straight-line fit over inclinations (fig 5; the paper finds c ≈ 3 decreasing with φ).

Tracer cases are used when their base flow is steady and their mean height lies in the bulk
of the base flow (:mod:`analysis.fields.bulk_region`; the paper drops y = 6 and 18 at θ = 22–23°
for boundary effects).  Every case left out keeps its reason (``reason``: the base flow's
status, the height, no tracer recorded, no viscosity) and its sinking velocity, and the note of
its inclination names it (:func:`left_out_text`), so a missing c says why it is missing
wherever it is shown (headline note, fig 4/5, log).

The jackknife replicates (one per left-out run) of c per inclination and of the c(φ) line
are kept (``c_replicate``, ``c_of_phi_*_replicate``): the predictor's band is recomputed from
them (:func:`analysis.comparison.steady.prediction_band`).

Reynolds number (§4.1): Re = ρ_m |v| / η with ρ_m = φ ρ_L, ρ_L = m_L / V = 6/π (table 1
units, d = 1); the paper's maximum is 0.185.  Which density: the paper writes Re = ρ_m v/η
without restating ρ_m; its only definition for a tracer in light particles is the effective
medium's ρ_m = φ ρ_L (§3.1, before eq. 3.1; eq. 3.8 with f = 0), so ρ_m is the bulk density of
the light medium at the tracer's height (φ of the base flow), not the tracer's density
m_H/V (which would make Re larger by m_H/φ), and the length is d = 1.
"""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

from analysis.core import paper
from analysis.core.contact import PARTICLE_VOLUME
from analysis.core.formatting import plus_minus
from analysis.core.variables import describe
from analysis.fields.bulk_region import bulk_limits
from analysis.fields.finished_cases import AnalysisSettings, is_steady
from analysis.fits.regression import LineFit, fit_line, fit_proportional, weighted_mean
from analysis.fits.resampling import jackknife_covariance, jackknife_stderr

#: the analysis settings (:class:`analysis.fields.finished_cases.AnalysisSettings`) that
#: drag_fit_dataset reads, its callees' included: what its rule passes
ANALYSIS_SETTINGS = ("bulk_exclusion", "surface_ratio", "error_floor")

LIGHT_DENSITY = 1.0 / PARTICLE_VOLUME  # ρ_L = m_L / V in m_L / d^3


def _profile(base: xr.Dataset, name: str, heights) -> np.ndarray:
    y, values = base["y"].values, base[name].values
    ok = np.isfinite(values)
    if ok.sum() < 2:
        return np.full(np.shape(heights), np.nan)
    return np.interp(heights, y[ok], values[ok], left=np.nan, right=np.nan)


def tracer_case_point(tracers: xr.Dataset, base: xr.Dataset, settings: AnalysisSettings) -> dict:
    """One point of fig 4 for a tracer case: x = ⟨η v⟩ ± error, y = (m_H − 1) cos θ."""
    theta = float(tracers.attrs["theta_deg"])
    mass_ratio = float(tracers.attrs["mass_ratio"])
    mean_height = 0.5 * (tracers["initial_height"].values + tracers["final_height"].values)
    velocity = tracers["sinking_velocity"].values
    eta = _profile(base, "viscosity", mean_height)
    phi = _profile(base, "packing_fraction", mean_height)
    eta_v = eta * velocity
    runs = tracers["block"].values
    run_ids = np.unique(runs)
    run_means = np.array([np.nanmean(eta_v[runs == r]) for r in run_ids])
    run_velocity = np.array([np.nanmean(velocity[runs == r]) for r in run_ids])
    n_runs = int(np.isfinite(run_means).sum())

    def stderr(values):
        values = values[np.isfinite(values)]
        return float(np.std(values, ddof=1) / math.sqrt(values.size)) if values.size >= 2 else math.nan

    lower, upper = bulk_limits(base, settings.bulk_exclusion, settings.surface_ratio)
    y_mean = float(np.nanmean(mean_height))
    reasons = []
    if not is_steady(base):
        reasons.append(f"base flow {base.attrs.get('steady_state_status')}")
    if not lower <= y_mean <= upper:
        reasons.append(f"mean height {y_mean:.2f} d outside the bulk [{lower:.2f}, {upper:.2f}] d")
    if velocity.size == 0:
        reasons.append("no tracer recorded")
    elif not np.isfinite(np.nanmean(run_means)):
        reasons.append("no viscosity at the tracer heights")
    eta_mean = float(np.nanmean(eta))
    phi_mean = float(np.nanmean(phi))
    v_mean = float(np.nanmean(run_velocity))
    return {
        "case": str(tracers.attrs.get("case")), "theta_deg": theta, "mass_ratio": mass_ratio,
        "tracer_height": float(tracers.attrs.get("tracer_height", np.nan)),
        "mean_height": y_mean, "n_tracers": int(velocity.size), "n_runs": n_runs,
        "net_force": (mass_ratio - 1.0) * math.cos(math.radians(theta)),
        "sinking_velocity": v_mean, "sinking_velocity_stderr": stderr(run_velocity),
        "viscosity": eta_mean, "packing_fraction": phi_mean,
        "viscosity_times_velocity": float(np.nanmean(run_means)),
        "viscosity_times_velocity_stderr": stderr(run_means),
        "reynolds_number": phi_mean * LIGHT_DENSITY * abs(v_mean) / eta_mean if eta_mean > 0 else math.nan,
        "used": not reasons, "reason": "; ".join(reasons) if reasons else "used",
    }


def left_out_text(points: list[dict]) -> str:
    """The left-out tracer cases of ``points``, each with its reason and how fast its
    tracers sank: 'case (base flow not_converged; sank at 0.109 ± 0.025, 48 tracers)'."""
    return "; ".join(
        f"{p['case']} ({p['reason']}; sank at {plus_minus(p['sinking_velocity'], p['sinking_velocity_stderr'], 3)}"
        f" d/(d/g)^0.5, {p['n_tracers']} tracers)" for p in points if not p["used"])


def _inclination_note(points: list[dict], c_pi: float) -> str:
    """Why c of an inclination is missing, and which of its tracer cases were left out."""
    used = [p for p in points if p["used"]]
    left = left_out_text(points)
    if math.isfinite(c_pi):
        return f"left out: {left}" if left else ""
    if not used:
        return f"no usable tracer case: {left}" if left else "no tracer case"
    velocities = ", ".join(f"{p['case']} v = {plus_minus(p['sinking_velocity'], p['sinking_velocity_stderr'], 3)}"
                           for p in used)
    return (f"no positive slope: the {len(used)} used tracer case(s) did not sink on average ({velocities})"
            + (f"; left out: {left}" if left else ""))


def fit_inclination(points: list[dict], settings: AnalysisSettings) -> dict:
    """cπ and c of one inclination from its used tracer points (fit x = k (m_H − 1) cosθ).

    Examples
    --------
    Tracers of m_H = 2-20 that obey the granular Stokes law (3.28), (m_H − 1) cosθ =
    c π η v, with c = 2.5 exactly give c back:

    >>> import math
    >>> from analysis.fields.finished_cases import AnalysisSettings
    >>> def point(m_H, c=2.5, theta=25.0):
    ...     force = (m_H - 1) * math.cos(math.radians(theta))
    ...     return {"used": True, "theta_deg": theta, "net_force": force,
    ...             "viscosity_times_velocity": force / (c * math.pi),
    ...             "viscosity_times_velocity_stderr": 0.01, "packing_fraction": 0.56}
    >>> fit = fit_inclination([point(m) for m in (2.0, 5.0, 10.0, 20.0)], AnalysisSettings())
    >>> round(fit["c"], 6), fit["n_cases"], fit["packing_fraction"]
    (2.5, 4, 0.56)
    """
    used = [p for p in points if p["used"]]
    theta = points[0]["theta_deg"]
    net = np.array([p["net_force"] for p in used])
    x = np.array([p["viscosity_times_velocity"] for p in used])
    x_err = np.array([p["viscosity_times_velocity_stderr"] for p in used])
    fit = fit_proportional(net, x, x_err, error_floor=settings.error_floor)
    k, k_err = fit.slope, fit.slope_stderr
    if math.isfinite(k) and k > 0:
        c_pi, c_pi_err = 1.0 / k, k_err / k**2
    else:
        c_pi, c_pi_err = math.nan, math.nan
    phis = np.array([p["packing_fraction"] for p in used])
    return {
        "theta_deg": theta, "n_cases": len(used),
        "c_pi": c_pi, "c_pi_stderr": c_pi_err,
        "c": c_pi / math.pi, "c_stderr": c_pi_err / math.pi,
        "packing_fraction": float(np.mean(phis)) if phis.size else math.nan,
        "packing_fraction_spread": float(np.std(phis, ddof=1)) if phis.size > 1 else math.nan,
        "mobility_slope": k, "mobility_slope_stderr": k_err, "chi2_reduced": fit.chi2_reduced,
        "note": _inclination_note(points, c_pi),
    }


def fit_drag_coefficient_of_packing(inclinations: list[dict], settings: AnalysisSettings) -> LineFit:
    """c(φ) = intercept + slope · φ over the inclinations with a finite c (fig 5)."""
    ok = [r for r in inclinations if math.isfinite(r["c"]) and math.isfinite(r["packing_fraction"])]
    return fit_line([r["packing_fraction"] for r in ok], [r["c"] for r in ok],
                    [r["c_stderr"] for r in ok], error_floor=settings.error_floor)


def _fit_inclinations(tracer_cases, settings: AnalysisSettings):
    """Points of every tracer case and the fit of each inclination."""
    points = [tracer_case_point(t, b, settings) for t, b in tracer_cases]
    by_theta = {}
    for p in points:
        by_theta.setdefault(p["theta_deg"], []).append(p)
    return points, [fit_inclination(by_theta[t], settings) for t in sorted(by_theta)]


def drag_fit_dataset(tracer_cases, settings: AnalysisSettings) -> xr.Dataset:
    """Fit of c per inclination and of c(φ) from ``(tracers, base_fields)`` pairs.

    Returns the Dataset of ``fits/drag.nc``: per tracer case (dim ``tracer_case``), per
    inclination (dim ``inclination``), c(φ) fit in the attributes.
    """
    points, inclinations = _fit_inclinations(tracer_cases, settings)
    line = fit_drag_coefficient_of_packing(inclinations, settings)
    line_errors = {"intercept_stderr": line.intercept_stderr, "slope_stderr": line.slope_stderr,
                   "covariance": line.covariance}
    run_sets = [set(np.unique(t["block"].values).tolist()) for t, _ in tracer_cases]
    runs = sorted(set.intersection(*run_sets)) if run_sets else []
    method = "weighted fit, Birge-inflated (fewer than two runs)"
    c_replicates = np.zeros((0, len(inclinations)))
    line_replicates = np.zeros((0, 2))
    if len(runs) >= 2:
        # delete-one-run jackknife of the whole fit (point errors recomputed in each replicate)
        replicates = []
        for run in runs:
            subset = [(t.isel(tracer=np.flatnonzero(t["block"].values != run)), b)
                      for t, b in tracer_cases]
            replicates.append(_fit_inclinations(subset, settings)[1])
        for i, row in enumerate(inclinations):
            err = jackknife_stderr([rep[i]["c"] for rep in replicates])
            row["c_stderr_fit"], row["c_stderr"] = row["c_stderr"], err
            row["c_pi_stderr"] = math.pi * err
            missing = sum(not math.isfinite(rep[i]["c"]) for rep in replicates)
            if math.isfinite(row["c"]) and missing:
                row["note"] = "; ".join(x for x in (
                    f"no error estimate: {missing} of {len(replicates)} delete-one-run replicates "
                    "gave no c (the tracers of the remaining runs did not sink on average)", row["note"]) if x)
        line = fit_drag_coefficient_of_packing(inclinations, settings)
        fixed = [row["c_stderr"] for row in inclinations]
        lines = [fit_drag_coefficient_of_packing(
            [{**rep[i], "c_stderr": fixed[i]} for i in range(len(rep))], settings) for rep in replicates]
        line_errors = {
            "intercept_stderr": jackknife_stderr([ln.intercept for ln in lines]),
            "slope_stderr": jackknife_stderr([ln.slope for ln in lines]),
            "covariance": jackknife_covariance([ln.intercept for ln in lines], [ln.slope for ln in lines]),
        }
        method = f"delete-one-run jackknife over {len(runs)} runs"
        c_replicates = np.array([[r["c"] for r in rep] for rep in replicates], dtype=float)
        line_replicates = np.array([[ln.intercept, ln.slope] for ln in lines], dtype=float)
    # units and long names: analysis.core.variables; what the per-case columns are taken from:
    case_columns = {
        "theta_deg": None, "mass_ratio": None, "tracer_height": None, "mean_height": None,
        "n_tracers": None, "n_runs": None, "net_force": None,
        "sinking_velocity": "mean over the tracers of the case",
        "sinking_velocity_stderr": "scatter of the runs",
        "viscosity": "base-flow viscosity at the tracer heights",
        "packing_fraction": "base-flow packing fraction at the tracer heights",
        "viscosity_times_velocity": "mean eta v (x axis of fig 4)",
        "viscosity_times_velocity_stderr": "scatter of the runs",
        "reynolds_number": None,
    }
    ds = xr.Dataset(coords={"tracer_case": ("tracer_case", [p["case"] for p in points])})
    for key, comment in case_columns.items():
        ds[key] = ("tracer_case", np.array([p[key] for p in points], dtype=float),
                   {"comment": comment} if comment else {})
    ds["used"] = ("tracer_case", np.array([int(p["used"]) for p in points]))
    ds["reason"] = ("tracer_case", np.array([p["reason"] for p in points], dtype=str))
    inclination_columns = ("c_pi", "c_pi_stderr", "c", "c_stderr", "packing_fraction",
                           "packing_fraction_spread", "n_cases", "chi2_reduced")
    ds = ds.assign_coords(inclination=("inclination", np.array([r["theta_deg"] for r in inclinations], dtype=float)))
    for key in inclination_columns:
        ds[key + ("_of_inclination" if key in ds else "")] = (
            "inclination", np.array([r[key] for r in inclinations], dtype=float))
    ds["note"] = ("inclination", np.array([r["note"] for r in inclinations], dtype=str))
    ds["c_replicate"] = (("replicate", "inclination"), c_replicates)
    ds["c_of_phi_intercept_replicate"] = ("replicate", line_replicates[:, 0])
    ds["c_of_phi_slope_replicate"] = ("replicate", line_replicates[:, 1])
    used_re = ds["reynolds_number"].where(ds["used"] == 1)
    max_re = float(used_re.max()) if np.isfinite(used_re).any() else math.nan
    ds.attrs.update({
        "title": "Drag on heavy tracers: (m_H - 1) cos(theta) = c pi eta v (eq. 3.28, figs 4-5)",
        "c_of_phi_intercept": line.intercept, "c_of_phi_slope": line.slope,
        "c_of_phi_intercept_stderr": line_errors["intercept_stderr"],
        "c_of_phi_slope_stderr": line_errors["slope_stderr"],
        "c_of_phi_covariance": line_errors["covariance"], "c_error_method": method,
        "c_of_phi_chi2_reduced": line.chi2_reduced, "c_of_phi_n_points": line.n_points,
        "max_reynolds_number": max_re, "paper_max_reynolds_number": paper.MAX_REYNOLDS_NUMBER.value,
        "light_density": LIGHT_DENSITY, "bulk_exclusion": settings.bulk_exclusion,
    })
    return describe(ds)


class DragCoefficientModel:
    """c as used downstream (T_E = cπηD, the predictor): c(φ) from the fit when two or more
    inclinations were fitted, clipped to the fitted φ range (no extrapolation); the single
    fitted c with one inclination; else the configured c.  ``description`` says which."""

    def __init__(self, coefficients: dict):
        fit = coefficients.get("c_of_phi") or {}
        points = [p for p in coefficients.get("c") or [] if p.get("c") is not None]
        self.constant = float(coefficients.get("c_configured", paper.DRAG_COEFFICIENT.value))
        self.intercept = fit.get("intercept")
        self.slope = fit.get("slope")
        phis = [p["packing_fraction"] for p in points]
        positive = (self.intercept is not None and self.slope is not None and len(points) >= 2
                    and min(self.intercept + self.slope * min(phis),
                            self.intercept + self.slope * max(phis)) > 0)
        if positive:
            self.phi_range = (min(phis), max(phis))
            self.kind = "fitted c(phi)"
            self.description = (f"c(phi) = {self.intercept:.4g} + ({self.slope:.4g}) phi fitted to "
                                f"{len(points)} inclinations, phi clipped to [{self.phi_range[0]:.3f}, "
                                f"{self.phi_range[1]:.3f}]")
        elif points:
            values = np.array([p["c"] for p in points])
            errors = np.array([p.get("c_stderr") or np.nan for p in points], dtype=float)
            self.constant = float(weighted_mean(values, errors)[0])
            self.intercept = self.slope = None
            self.kind = "fitted c (constant)"
            where = ", ".join(f"{p['theta_deg']:g}" for p in points)
            why = ("one inclination: no c(phi) trend" if len(points) == 1 else
                   "the linear c(phi) turns non-positive in the fitted range")
            self.description = (f"c = {self.constant:.4g}, weighted mean of the c fitted at theta = "
                                f"{where} deg ({why})")
        else:
            self.intercept = self.slope = None
            self.kind = "configured c"
            self.description = (f"configured c = {self.constant:g} ("
                                + coefficients.get("c_source", "no tracer fit") + ")")

    def __call__(self, phi):
        if self.intercept is None:
            return np.full(np.shape(phi), self.constant) if np.ndim(phi) else self.constant
        phi = np.clip(phi, *self.phi_range)
        value = self.intercept + self.slope * phi
        return value if np.ndim(value) else float(value)


def drag_model_replicates(coefficients: dict) -> list[DragCoefficientModel]:
    """The c model of each delete-one-run jackknife replicate of the tracer fit: the c of
    every inclination and the c(φ) line refitted with run j left out (``c_replicates``,
    ``c_of_phi.*_replicates`` of coefficients.json), in the same
    :class:`DragCoefficientModel` rules.  Empty when c is the configured value, or when the
    replicates are missing or incomplete (then the predictor's band has no c part)."""
    if DragCoefficientModel(coefficients).kind == "configured c":
        return []
    rows = [p for p in coefficients.get("c") or [] if p.get("c") is not None]
    lengths = {len(p.get("c_replicates") or []) for p in rows}
    fit = coefficients.get("c_of_phi")
    if fit:
        lengths |= {len(fit.get("intercept_replicates") or []), len(fit.get("slope_replicates") or [])}
    n = min(lengths) if lengths else 0
    if n < 2 or len(lengths) != 1:
        return []
    values = [p["c_replicates"] for p in rows] + ([fit["intercept_replicates"], fit["slope_replicates"]] if fit else [])
    if any(v is None for column in values for v in column):
        return []
    models = []
    for j in range(n):
        doc = dict(coefficients)
        doc["c"] = [{**p, "c": p["c_replicates"][j]} if p.get("c") is not None else p
                    for p in coefficients["c"]]
        if fit:
            doc["c_of_phi"] = {**fit, "intercept": fit["intercept_replicates"][j],
                               "slope": fit["slope_replicates"][j]}
        models.append(DragCoefficientModel(doc))
    return models
