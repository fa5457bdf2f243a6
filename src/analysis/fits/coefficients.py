"""The fitted model coefficients of a scene: ``results/<scene>/fits/coefficients.json``.

Keys
----
b, b_stderr, b_error_method, b_stderr_fit, b_stderr_statistical, b_chi2_reduced, b_n_points
    the **pooled** slope of D = b γ̇ (eq. 3.31, fig 12; :mod:`analysis.fits.diffusivity_fit`):
    every steady mixture and every steady base flow of μp = 0.5; its standard error
    (delete-one-block jackknife; the fit's own errors for comparison); null when the scene
    has no mixture study or too few points.  ``b_replicates``: the jackknife replicates.
b_paper_subset
    {b, b_stderr, b_stderr_fit, chi2_reduced, n_points, cases, description, replicates}: b
    fitted on the paper's fig-12 cases only (θ = 25°, m_H 1.5–3, 50:50), the headline b;
    null when the scene has none of them.
b_used, b_source, b_used_fit, b_used_replicates
    the b the predictor uses: the paper's subset b where the scene has it (the paper's
    0.041 is that fit, and §4.3 uses it), else the pooled b, else the configured
    ``continuum.b``; ``b_used_fit`` says which ("paper_subset", "pooled", "configured"), and
    ``b_used_replicates`` are its jackknife replicates (empty for the configured b).
c, c_error_method
    list of {theta_deg, packing_fraction, c, c_stderr, c_pi, c_pi_stderr, n_cases, note,
    c_replicates}, one per inclination with tracer cases (eq. 3.28, fig 4;
    :mod:`analysis.fits.drag`); errors from the delete-one-run jackknife, whose replicate values
    are ``c_replicates``; ``note`` names the left-out tracer cases and why.
c_of_phi
    {intercept, slope, intercept_stderr, slope_stderr, covariance, chi2_reduced, n_points,
    intercept_replicates, slope_replicates} of c(φ) = intercept + slope φ (fig 5); null
    without two fitted inclinations.
    Also ``slope_interval_2sigma``, ``resolvable_slope`` (2σ of the slope),
    ``tracers_per_inclination`` and ``tracers_needed`` (per inclination, for the measured
    slope to lie 2σ from zero; :func:`analysis.fits.drag.trend_resolution`).
    Each row of ``c`` also has n_tracers, n_masses, free_fit_intercept(_stderr) and
    ``linearity`` (:func:`analysis.fits.drag.linearity_verdict`).
window_checks
    list of {window_check, window_reference_case, window_theta_deg, window_record_time, …,
    window_difference, window_difference_stderr, window_verdict}: ηv of a tracer case
    recorded over a longer window against the case of the paper's window.
c_from
    the drag fit of another scene the c comes from (the scene's ``drag_from``), or null.
c_configured, c_source, c_model
    the configured ``continuum.c`` (used when the scene has no tracers), where the c used
    downstream comes from, and its description (:class:`analysis.fits.drag.DragCoefficientModel`).
species_ratio
    {k, k_stderr, n_points} of D_H = k D_L.
max_reynolds_number
    largest Re = ρ_m v/η of the used tracer cases (paper 0.185).
diffusivity_points, drag_points
    the points used by the fits (and the tracer cases left out, with the reason).
settings
    the scene's analysis settings.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import xarray as xr

from analysis.fields.finished_cases import AnalysisSettings
from analysis.fits.drag import DragCoefficientModel

#: the analysis settings (:class:`analysis.fields.finished_cases.AnalysisSettings`) that
#: coefficients_document reads, its callees' included: what its rule passes
ANALYSIS_SETTINGS = ("diffusivity_slope", "drag_coefficient")


def _number(value):
    if value is None:
        return None
    if isinstance(value, (np.integer, int)):
        return int(value)
    value = float(value)
    return value if math.isfinite(value) else None


def _records(ds: xr.Dataset, dim: str, names) -> list[dict]:
    out = []
    for i in range(ds.sizes[dim]):
        row = {}
        for name in names:
            if name not in ds.variables:  # a fit written before the variable existed
                row[name] = None
                continue
            value = ds[name].values[i] if name in ds else ds.coords[name].values[i]
            row[name] = str(value) if isinstance(value, (str, np.str_)) else _number(value)
        out.append(row)
    return out


def _numbers(values) -> list:
    """A JSON list of numbers (NaN -> null)."""
    return [_number(v) for v in np.asarray(values, dtype=float).ravel()]


def coefficients_document(scene_name: str, settings: AnalysisSettings,
                          diffusivity: xr.Dataset | None = None,
                          drag: xr.Dataset | None = None, drag_from: str | None = None) -> dict:
    """Assemble the coefficients document from the fit Datasets (either may be absent).
    ``drag_from`` names the file ``drag`` was read from when it is another scene's tracer
    fit (the scene's ``drag_from``), None when it is the scene's own."""
    doc: dict = {"scene": scene_name, "c_from": drag_from}
    if diffusivity is not None:
        a = diffusivity.attrs
        doc.update({k: _number(a.get(k)) for k in (
            "b", "b_stderr", "b_stderr_fit", "b_stderr_statistical", "b_chi2_reduced", "b_n_points")})
        doc["b_error_method"] = str(a.get("b_error_method", ""))
        doc["species_ratio"] = {"k": _number(a.get("species_ratio")),
                                "k_stderr": _number(a.get("species_ratio_stderr")),
                                "n_points": _number(a.get("species_ratio_n_points"))}
        doc["diffusivity_points"] = _records(diffusivity, "point", (
            "case", "study", "species", "theta_deg", "mass_ratio", "heavy_fraction_total", "y",
            "shear_rate", "shear_rate_stderr", "diffusivity", "diffusivity_stderr"))
        doc["diffusivity_excluded_cases"] = a.get("excluded_cases", "")
        doc["b_pooled_description"] = str(a.get("b_pooled_description", ""))
        doc["b_replicates"] = _numbers(diffusivity["b_replicate"].values) if "b_replicate" in diffusivity else []
        subset_b = _number(a.get("b_paper_subset"))
        doc["b_paper_subset"] = None if subset_b is None else {
            "b": subset_b, "b_stderr": _number(a.get("b_paper_subset_stderr")),
            "b_stderr_fit": _number(a.get("b_paper_subset_stderr_fit")),
            "chi2_reduced": _number(a.get("b_paper_subset_chi2_reduced")),
            "n_points": _number(a.get("b_paper_subset_n_points")),
            "cases": str(a.get("b_paper_subset_cases", "")),
            "description": str(a.get("b_paper_subset_description", "")),
            "replicates": (_numbers(diffusivity["b_paper_subset_replicate"].values)
                           if "b_paper_subset_replicate" in diffusivity else []),
        }
    else:
        doc.update({"b": None, "b_stderr": None, "b_stderr_statistical": None,
                    "b_chi2_reduced": None, "b_n_points": 0, "species_ratio": None,
                    "diffusivity_points": [], "b_paper_subset": None, "b_replicates": []})
    b, subset = doc["b"], doc["b_paper_subset"]
    if subset is not None and subset["b"] > 0:
        doc["b_used"], doc["b_used_fit"] = subset["b"], "paper_subset"
        doc["b_used_replicates"] = subset["replicates"]
        doc["b_source"] = f"fitted on the paper's subset, {subset['description']} (section 4.2, fig 12)"
    elif b is not None and b > 0:
        doc["b_used"], doc["b_used_fit"], doc["b_used_replicates"] = b, "pooled", doc["b_replicates"]
        doc["b_source"] = ("fitted on the pooled cases (" + doc.get("b_pooled_description", "")
                           + "): the scene has none of the paper's fig-12 cases (section 4.2)")
    else:
        doc["b_used"], doc["b_used_fit"], doc["b_used_replicates"] = settings.diffusivity_slope, "configured", []
        doc["b_source"] = (f"configured continuum.b = {settings.diffusivity_slope:g}: "
                           + ("the scene has no mixture study" if diffusivity is None else
                              "too few usable bins for a fit"))
    doc["c_configured"] = settings.drag_coefficient
    if drag is not None:
        c_rows = []
        for i, theta in enumerate(drag["inclination"].values):
            c_rows.append({
                "theta_deg": float(theta),
                "packing_fraction": _number(drag["packing_fraction_of_inclination"].values[i]),
                "c": _number(drag["c"].values[i]), "c_stderr": _number(drag["c_stderr"].values[i]),
                "c_pi": _number(drag["c_pi"].values[i]),
                "c_pi_stderr": _number(drag["c_pi_stderr"].values[i]),
                "n_cases": _number(drag["n_cases"].values[i]),
                "n_tracers": _number(drag["n_tracers_of_inclination"].values[i]) if "n_tracers_of_inclination" in drag else None,
                "n_masses": _number(drag["n_masses"].values[i]) if "n_masses" in drag else None,
                "free_fit_intercept": _number(drag["free_fit_intercept"].values[i]) if "free_fit_intercept" in drag else None,
                "free_fit_intercept_stderr": (_number(drag["free_fit_intercept_stderr"].values[i])
                                              if "free_fit_intercept_stderr" in drag else None),
                "linearity": str(drag["linearity"].values[i]) if "linearity" in drag else "",
                "note": str(drag["note"].values[i]),
                "design_note": str(drag["design_note"].values[i]) if "design_note" in drag else "",
                "c_replicates": (_numbers(drag["c_replicate"].values[:, i]) if "c_replicate" in drag else []),
            })
        doc["c"] = c_rows
        a = drag.attrs
        if _number(a.get("c_of_phi_slope")) is not None:
            doc["c_of_phi"] = {k: _number(a.get(f"c_of_phi_{k}")) for k in (
                "intercept", "slope", "intercept_stderr", "slope_stderr", "covariance",
                "chi2_reduced", "n_points", "resolvable_slope", "tracers_per_inclination")}
            interval = a.get("c_of_phi_slope_interval_2sigma")
            doc["c_of_phi"]["slope_interval_2sigma"] = (None if interval is None else
                                                         [_number(v) for v in np.ravel(interval)])
            needed = _number(a.get("c_of_phi_tracers_needed"))
            doc["c_of_phi"]["tracers_needed"] = None if needed is None or needed < 0 else needed
            for k in ("intercept", "slope"):
                name = f"c_of_phi_{k}_replicate"
                doc["c_of_phi"][f"{k}_replicates"] = _numbers(drag[name].values) if name in drag else []
        else:
            doc["c_of_phi"] = None
        doc["window_checks"] = (_records(drag, "window_check", (
            "window_check", "window_reference_case", "window_theta_deg", "window_record_time",
            "window_reference_record_time", "window_eta_v", "window_eta_v_stderr",
            "window_reference_eta_v", "window_reference_eta_v_stderr", "window_difference",
            "window_difference_stderr", "window_verdict")) if "window_check" in drag.dims else [])
        doc["max_reynolds_number"] = _number(a.get("max_reynolds_number"))
        doc["c_error_method"] = str(a.get("c_error_method", ""))
        doc["drag_points"] = _records(drag, "tracer_case", (
            "tracer_case", "theta_deg", "mass_ratio", "tracer_height", "mean_height",
            "net_force", "sinking_velocity", "sinking_velocity_stderr", "viscosity",
            "packing_fraction", "viscosity_times_velocity", "viscosity_times_velocity_stderr",
            "reynolds_number", "record_time", "used", "reason"))
        doc["c_source"] = ("tracer fit (section 4.1, figs 4-5)" if drag_from is None else
                           f"tracer fit of another scene, {drag_from} (section 4.1, figs 4-5)")
        if not any(r["c"] is not None for r in c_rows):
            why = "; ".join(f"theta = {r['theta_deg']:g} deg: {r['note']}" for r in c_rows if r["note"])
            doc["c_source"] = ("no usable tracer fit" + (f" ({why})" if why else "")
                               + ": configured continuum.c used")
    else:
        doc.update({"c": [], "c_of_phi": None, "max_reynolds_number": None, "drag_points": [],
                    "c_source": (f"configured continuum.c = {settings.drag_coefficient:g}: "
                                 "the scene has no tracer study")})
    model = DragCoefficientModel(doc)
    doc["c_model"] = model.description
    doc["c_model_kind"] = model.kind
    doc["settings"] = settings.as_dict()
    return doc


def read_coefficients(path) -> dict:
    return json.loads(Path(path).read_text())
