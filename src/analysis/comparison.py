"""Continuum predictor against the DEM mixture cases (§4.3, figs 15–17).

For each DEM mixture case the combined flow–segregation model (:func:`analysis.continuum.predict`,
eqs 3.32–3.43, 4.2–4.4) is evaluated at the case's θ, m_H and f_T with the *fitted* b
(D = b γ̇, fig 12) and c(φ) (fig 5) from ``coefficients.json``.  The layer height is chosen so
that the model holds the same particle inventory per area as the DEM layer,
H = (∫ φ_DEM dy) / φ_model.

The prediction is sampled at the DEM bin centres and compared over the bulk bins
(:mod:`analysis.bulk_region`) for f, v_x, γ̇, τ_xy, φ (and the inertial number
I = γ̇ / sqrt(P/ρ_mix), ρ_mix = [f m_H + (1 − f)]/V, from the DEM fields for fig 15):

    RMS = sqrt(mean_bulk (X_model − X_DEM)²),    max |X_model − X_DEM|,
    normalised RMS = sqrt(mean_bulk ((X_model − X_DEM)/σ_DEM)²)

(the last is ≈ 1 when the model is right within the DEM's statistical errors).
"""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

from .bulk_region import bulk_mask
from .finished_cases import AnalysisSettings, steady_state_status
from .continuum import PARTICLE_VOLUME, predict
from .variables import describe, reduced_units

COMPARED = ("heavy_fraction", "velocity_x", "shear_rate", "shear_stress", "packing_fraction",
            "inertial_number")


def dem_inertial_number(dem: xr.Dataset):
    """I = γ̇ / sqrt(P/ρ_mix) of the DEM fields, with a first-order error."""
    f = np.nan_to_num(dem["heavy_fraction"].values)
    mass_ratio = float(dem.attrs.get("mass_ratio", 1.0))
    rho = (f * mass_ratio + (1 - f)) / PARTICLE_VOLUME
    rate, pressure = dem["shear_rate"].values, dem["pressure"].values
    with np.errstate(invalid="ignore", divide="ignore"):
        value = rate / np.sqrt(pressure / rho)
        err = np.abs(value) * np.sqrt((dem["shear_rate_stderr"].values / rate) ** 2
                                      + (0.5 * dem["pressure_stderr"].values / pressure) ** 2)
    return np.where(pressure > 0, value, np.nan), np.where(pressure > 0, err, np.nan)


def predict_for_case(dem: xr.Dataset, b: float, drag_model) -> xr.Dataset:
    """Predictor at the DEM case's θ, m_H, f_T (its fields' attributes) with H matched to
    the DEM inventory."""
    theta_deg, mass_ratio = float(dem.attrs["theta_deg"]), float(dem.attrs["mass_ratio"])
    heavy_fraction = float(dem.attrs["heavy_fraction_total"])
    nominal_height = float(dem.attrs["layer_height_nominal"])
    solid_height = float((dem["packing_fraction"].fillna(0.0) * dem.attrs["bin_width"]).sum())
    first = predict(theta_deg, mass_ratio, heavy_fraction, nominal_height, b=b, c=drag_model)
    height = solid_height / float(first["packing_fraction"].mean())
    prediction = predict(theta_deg, mass_ratio, heavy_fraction, height, b=b, c=drag_model)
    prediction.attrs.update({
        "height_source": "DEM inventory: height = integral(phi dy) / phi_model",
        "dem_solid_height": solid_height, "dem_case": str(dem.attrs.get("case", "")),
        "drag_coefficient_model": getattr(drag_model, "description", str(drag_model)),
    })
    return prediction


def compare(dem: xr.Dataset, prediction: xr.Dataset, settings: AnalysisSettings) -> xr.Dataset:
    """Prediction at the DEM bins, differences and bulk metrics (``comparison.nc``)."""
    y = dem["y"].values
    mask = bulk_mask(dem, settings.bulk_exclusion, settings.surface_ratio)
    y_model = prediction["y"].values
    out = xr.Dataset(coords={
        "y": ("y", y, {"comment": "DEM bin centres"}), "variable": ("variable", list(COMPARED))})
    out["in_bulk"] = ("y", mask.astype(int))
    rms, max_abs, rms_norm, n_bins = [], [], [], []
    for name in COMPARED:
        if name == "inertial_number":
            value, err = dem_inertial_number(dem)
        else:
            value, err = dem[name].values, dem[f"{name}_stderr"].values
        model = np.interp(y, y_model, prediction[name].values, left=np.nan, right=np.nan)
        diff = model - value
        out[f"dem_{name}"] = ("y", value)
        out[f"dem_{name}_stderr"] = ("y", err)
        out[f"predicted_{name}"] = ("y", model)
        out[f"difference_{name}"] = ("y", diff)
        ok = mask & np.isfinite(diff)
        n = int(ok.sum())
        n_bins.append(n)
        rms.append(float(np.sqrt(np.mean(diff[ok] ** 2))) if n else math.nan)
        max_abs.append(float(np.max(np.abs(diff[ok]))) if n else math.nan)
        ok_err = ok & np.isfinite(err) & (err > 0)
        rms_norm.append(float(np.sqrt(np.mean((diff[ok_err] / err[ok_err]) ** 2))) if ok_err.any() else math.nan)
    out["rms_difference"] = ("variable", rms)
    out["max_abs_difference"] = ("variable", max_abs)
    out["rms_normalised_difference"] = ("variable", rms_norm)
    out["n_bulk_bins"] = ("variable", n_bins)
    out["variable_units"] = ("variable", [reduced_units(n) for n in COMPARED])
    out.attrs.update({
        "title": "Continuum prediction against DEM (section 4.3, figs 15-17)",
        "case": str(dem.attrs.get("case", "")), "theta_deg": float(dem.attrs["theta_deg"]),
        "mass_ratio": float(dem.attrs["mass_ratio"]),
        "heavy_fraction_total": float(dem.attrs.get("heavy_fraction_total", math.nan)),
        "steady_state_status": steady_state_status(dem),
        "b": float(prediction.attrs["b"]), "c": float(prediction.attrs["c"]),
        "drag_coefficient_model": prediction.attrs.get("drag_coefficient_model", ""),
        "prediction_height": float(prediction.attrs["height"]),
        "bulk_exclusion": settings.bulk_exclusion,
    })
    return describe(out)
