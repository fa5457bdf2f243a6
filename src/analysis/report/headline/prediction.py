"""Headline rows of the predictor against the DEM (§4.3, figs 15-17): f(y), the heavy
centre of mass, v_x, γ̇ and φ per mixture, with their verdicts."""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

from analysis.comparison.flow_misses import flow_disagreement_reason, variable_units
from analysis.comparison.steady import disagreement_reason
from analysis.core.formatting import is_finite_number, plus_minus
from analysis.fields.steady_state import ONE_SIDED
from analysis.report.headline.common import (
    AGREE,
    DISAGREE,
    INSUFFICIENT,
    NOT_CERTIFIED,
    _certified,
    _rms_verdict,
    _row,
    one_sided_note,
)


def comparison_rows(comparisons) -> list[dict]:
    section = "section 4.3, figs 15-17"
    rows = []
    for comp in comparisons:
        variables = list(comp["variable"].values)
        i = variables.index("heavy_fraction")
        rms, norm = float(comp["rms_difference"].values[i]), float(comp["rms_normalised_difference"].values[i])
        others = ", ".join(f"{v}: {comp['rms_difference'].values[j]:.3g}" for j, v in enumerate(variables)
                           if v != "heavy_fraction")
        status = comp.attrs.get("steady_state_status", "steady")
        if not is_finite_number(norm) or status not in ("steady", ONE_SIDED):
            v = INSUFFICIENT
        else:
            v = AGREE if norm <= 2.0 else DISAGREE
        certified = "" if status == "steady" else f"case {status}; "
        if status == ONE_SIDED and v != INSUFFICIENT:
            v, certified = NOT_CERTIFIED, one_sided_note(v) + "; "
        offset = ""
        if "velocity_offset" in comp:
            offset = (f"; no-slip plane of the model at δ = "
                      f"{plus_minus(float(comp['velocity_offset']), float(comp['velocity_offset_stderr']), 2)} d "
                      "above the DEM's y = 0 (best v_x(y − δ) over the bulk)")
        reason = (f"disagree because: {disagreement_reason(comp)}; " if v == DISAGREE
                  and "dem_heavy_centre_of_mass" in comp else "")
        rows.append(_row(f"predictor vs DEM f(y), {comp.attrs['case']}", "matches well (no number given)",
                         f"RMS {rms:.3g}, max {comp['max_abs_difference'].values[i]:.3g}, RMS/σ = {norm:.3g}",
                         v, certified + reason
                         + "agree = within 2σ on average (RMS/σ ≤ 2), σ² = σ_DEM² + σ_model²; "
                         + comp.attrs.get("band_note", "no model band") + "; "
                         + comp.attrs.get("drag_coefficient_packing_note", "") + offset
                         + f"; other RMS: {others}", section, f"prediction/{comp.attrs['case']}"))
        rows += _weight_coordinate_rows(comp, status, section)
        rows += _profile_rows(comp, status, section)
        rows += _centre_of_mass_rows(comp, status, section)
    return rows


def _weight_coordinate_rows(comp: xr.Dataset, status: str, section: str) -> list[dict]:
    """f of the predictor at the DEM's own weight fraction above each bin, M/M(0)
    (:func:`analysis.comparison.steady.predicted_on_dem_weight`): the DEM's φ(y) taken out."""
    if "rms_normalised_difference_on_dem_weight" not in comp:
        return []
    rms, norm = (float(comp[k]) for k in ("rms_difference_on_dem_weight", "rms_normalised_difference_on_dem_weight"))
    v, prefix = _certified(_rms_verdict(norm), status)
    model_y, model_err = (float(comp["predicted_heavy_centre_of_mass_on_dem_weight"]),
                          float(comp["predicted_heavy_centre_of_mass_on_dem_weight_stderr"]))
    dem_y, dem_err = float(comp["dem_heavy_centre_of_mass"]), float(comp["dem_heavy_centre_of_mass_stderr"])
    diff, err = model_y - dem_y, math.hypot(np.nan_to_num(dem_err), np.nan_to_num(model_err))
    return [_row(f"predictor vs DEM f at the DEM's weight above (its φ(y) taken out), {comp.attrs['case']}",
                 "— (not in the paper)",
                 f"RMS {rms:.3g}, RMS/σ = {norm:.3g}; heavy centre of mass {plus_minus(model_y, model_err, 3)} "
                 f"against {plus_minus(dem_y, dem_err, 3)} d (difference {plus_minus(diff, err, 3)})", v,
                 prefix + "the predicted f depends on the weight above only (eq. 4.2 with τ_xy = −sinθ M): "
                 "at the DEM's own M/M(0) of each bin, the DEM's φ(y) (looser near the base and the surface "
                 "than the model's uniform φ) no longer enters, and what differs is the segregation model "
                 "with its b and c; agree = RMS/σ ≤ 2, σ² = σ_DEM² + σ_model²", section,
                 f"prediction/on_dem_weight/{comp.attrs['case']}")]


#: the flow profiles compared beside f(y) in the headline (figs 15-17 show them)
PROFILE_ROWS = {"velocity_x": "v_x(y)", "shear_rate": "γ̇(y)", "packing_fraction": "φ(y)"}


def _profile_rows(comp: xr.Dataset, status: str, section: str) -> list[dict]:
    """v_x, γ̇ and φ of the predictor against the DEM: RMS/σ over the bulk, agree ≤ 2."""
    rows = []
    variables = list(comp["variable"].values)
    for name, label in PROFILE_ROWS.items():
        if name not in variables:
            continue
        j = variables.index(name)
        rms, norm = float(comp["rms_difference"].values[j]), float(comp["rms_normalised_difference"].values[j])
        v, prefix = _certified(_rms_verdict(norm), status)
        units = variable_units(comp, name)
        errors = comp.attrs.get("dem_flow_errors")
        reason = flow_disagreement_reason(comp, name) if v == DISAGREE else ""
        rows.append(_row(f"predictor vs DEM {label}, {comp.attrs['case']}", "matches (figs 15-17)",
                         f"RMS {rms:.3g}{' ' + units if units else ''}, RMS/σ = {norm:.3g}", v,
                         prefix + (f"disagree because: {reason}; " if reason else "")
                         + "agree = RMS/σ ≤ 2 over the bulk, σ² = σ_DEM² + σ_model²"
                         + (f"; {errors}" if errors else ""), section,
                         f"prediction/{name}/{comp.attrs['case']}"))
    return rows


def _centre_of_mass_rows(comp: xr.Dataset, status: str, section: str) -> list[dict]:
    """The heavy particles' centre of mass of the predictor against the DEM's."""
    if "dem_heavy_centre_of_mass" not in comp:
        return []
    dem_y, dem_err = float(comp["dem_heavy_centre_of_mass"]), float(comp["dem_heavy_centre_of_mass_stderr"])
    model_y, model_err = (float(comp["predicted_heavy_centre_of_mass"]),
                          float(comp["predicted_heavy_centre_of_mass_stderr"]))
    diff, err = model_y - dem_y, math.hypot(dem_err, np.nan_to_num(model_err))
    v = (INSUFFICIENT if not (is_finite_number(diff) and is_finite_number(err) and err > 0)
         else AGREE if abs(diff) <= 2.0 * err else DISAGREE)
    v, prefix = _certified(v, status)
    reason = f"disagree because: {disagreement_reason(comp)}; " if v == DISAGREE else ""
    return [_row(f"heavy-particle centre of mass, predictor against DEM, {comp.attrs['case']}",
                 "matches (figs 15-17)",
                 f"{plus_minus(model_y, model_err, 3)} against {plus_minus(dem_y, dem_err, 3)} d "
                 f"(difference {plus_minus(diff, err, 3)})", v,
                 prefix + reason + "agree = within 2σ; the predictor's error is its band taken as fully "
                 "correlated over the bins", section, f"prediction/heavy_centre_of_mass/{comp.attrs['case']}")]


def calibrated_comparison_rows(comparisons) -> list[dict]:
    """The rows of :func:`comparison_rows` for the predictor run with this DEM's fitted
    rheology (``comparison_calibrated.nc``, :mod:`analysis.fits.rheology`) instead of table
    2: the same verdicts, quantities named "predictor with this DEM's rheology", keys under
    ``calibrated/``."""
    rows = comparison_rows(comparisons)
    sources = {str(c.attrs.get("case")): c.attrs.get("rheology_source", "a rheology fit file")
               for c in comparisons}
    for row in rows:
        row["quantity"] = row["quantity"].replace("predictor", "predictor with this DEM's rheology", 1)
        case = row["key"].rsplit("/", 1)[-1]
        row["note"] = f"rheology: {sources.get(case, 'a rheology fit file')}; {row['note']}"
        row["key"] = f"calibrated/{row['key']}"
    return rows
