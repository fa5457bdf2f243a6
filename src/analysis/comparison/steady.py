"""Continuum predictor against the DEM mixture cases (§4.3, figs 15–17).

For each DEM mixture case the combined flow–segregation model (:func:`analysis.continuum.predict`,
eqs 3.32–3.43, 4.2–4.4) is evaluated at the case's θ, m_H and f_T with the *fitted* b
(D = b γ̇, fig 12) and c(φ) (fig 5) from ``coefficients.json``.  The layer height is chosen so
that the model holds the same particle inventory per area as the DEM layer,
H = (∫ φ_DEM dy) / φ_model.

The prediction is sampled at the DEM bin centres and compared over the bulk bins
(:mod:`analysis.fields.bulk_region`) for f, v_x, γ̇, τ_xy, φ (and the inertial number
I = γ̇ / sqrt(P/ρ_mix), ρ_mix = [f m_H + (1 − f)]/V, from the DEM fields for fig 15):

    RMS = sqrt(mean_bulk (X_model − X_DEM)²),    max |X_model − X_DEM|,
    normalised RMS = sqrt(mean_bulk ((X_model − X_DEM)/σ_DEM)²)

(the last is ≈ 1 when the model is right within the DEM's statistical errors).

Model band (:func:`predict_with_band`).  b and c(φ) are fitted with delete-one-block /
delete-one-run jackknives; the prediction is recomputed for each replicate b_(−j) (c held)
and each replicate c(φ)_(−j) (b held), and at each height

    σ_model(y)² = σ_b(y)² + σ_c(y)²,   σ_b² = (n − 1)/n Σ_j (X_(−j)(y) − X̄(y))²

(b and c come from different runs, so their parts add in quadrature).  The normalised RMS
then uses σ² = σ_DEM² + σ_model², so "agree" (RMS/σ ≤ 2) means agreement within both the
DEM's and the model's uncertainty.  With configured b and c there are no replicates and the
band is zero (``band_note`` says so).

c(φ) at the DEM's φ.  The model's φ is uniform, the table-2 φ(θ) of eq. 3.34, while the
tracer fit gives c as a function of the measured φ; c is evaluated at the DEM case's bulk φ
(:func:`analysis.fields.bulk_region.bulk_mean_packing_fraction`), and both φ and both c values are
kept in the attributes, with their difference in ``drag_coefficient_packing_note``.

The no-slip plane.  The DEM's y = 0 is the plane through the highest base-particle centre;
the model's v_x = 0 at its y = 0 (3.43), and where the DEM layer really slips or sticks is
not fixed by the paper.  :func:`fit_velocity_offset` measures it: the shift δ for which the
predicted v_x(y − δ) best matches the DEM's v_x over the bulk (weighted least squares, error
from the curvature of χ², Birge-inflated), stored as ``velocity_offset`` (δ > 0: the model's
no-slip plane lies above the DEM's y = 0).  The comparison itself is made unshifted.

Heavy-particle centre of mass (issue 20, point 5).  Over the whole layer, with the heavy
number density n_H ∝ f φ,

    y_H = Σ y f φ / Σ f φ                                                   (per bin)

for the DEM (its f and φ) and for the predictor (its f and φ at the DEM bins, zero above
its height); the DEM's error that of its own segment series with their correlation where the
fields hold one (:mod:`analysis.fields.steady_errors`; a propagation of the bins' f errors as
independent misses that the slow mode moves heavy particles from one bin to the next), else
from the bins' f errors as independent; the predictor's from its band taken as fully
correlated over the bins (an upper bound).  The DEM's f errors themselves are those of the
production mean with the correlation of the equilibration segments (the same module): the
5 production blocks of 20 (d/g)^½ are correlated and understate them by a median factor of
1.8–2.7 in the mixing zone.  So are the errors of v_x, γ̇ and φ where the fields hold
their segment series (mixtures run since issue 33 point 4); the mixtures run before keep
their block errors for these, which understate them.  And the case's own
b: the proportional fit of the mixture's D = f D_H + (1 − f) D_L against γ̇ over its bulk
bins (eq. 3.31), to set beside the b the predictor used (:func:`case_diffusivity_slope`);
with the no-slip offset and c at the DEM's φ these are the numbers a disagreement is
explained by (:func:`disagreement_reason`).

Boundary layers (calibrated predictor).  With ``boundary_layers`` the uniform prediction is
mapped onto a layer whose φ(y) and I(y) near the base and the surface are a measured base
flow's (:mod:`analysis.continuum._boundary`); ``rms_difference_weight_fraction_above``
measures how far the predicted weight above each height, M(y)/M(0), is from the DEM's.

f on the DEM's own weight coordinate.  With τ_xy = −sinθ M (3.32), k = κ/M in (4.2): the
predicted f is a function of the weight fraction above, u = M(y)/M(0), only, and φ(y) enters
only through the map from u to y.  The model's φ is uniform; the DEM's is not (looser near the
base and the surface).  :func:`predicted_on_dem_weight` evaluates the prediction at the DEM's
own u of each bin,

    u_i = [½ w_i + Σ_{j>i} w_j] / Σ_j w_j,   w_j = φ_j [1 + (m_H − 1) f_j] Δy      (3.35)

so that f_model(u_i) − f_DEM,i measures the segregation model (4.2, with its b and c) without
the rheology's φ(y); the difference from the comparison at equal y is the part the DEM's φ(y)
makes.  Its RMS, RMS/σ and heavy centre of mass (with the DEM's φ) are stored beside the
others (``*_on_dem_weight``).
"""

from __future__ import annotations

import math

import numpy as np
import xarray as xr
from scipy.optimize import minimize_scalar

from analysis.comparison.flow_misses import composition_spread
from analysis.continuum import PARTICLE_VOLUME, BoundaryLayers, predict, with_boundary_layers
from analysis.core.variables import describe, reduced_units
from analysis.fields.bulk_region import bulk_mask, bulk_mean_packing_fraction
from analysis.fields.finished_cases import AnalysisSettings, steady_state_status
from analysis.fields.steady_errors import MINIMUM_SEGMENTS
from analysis.fits.regression import fit_proportional
from analysis.fits.resampling import jackknife_stderr

#: the analysis settings (:class:`analysis.fields.finished_cases.AnalysisSettings`) that
#: predict_with_band and compare reads, its callees' included: what its rule passes
ANALYSIS_SETTINGS = ("bulk_exclusion", "surface_ratio")

COMPARED = ("heavy_fraction", "velocity_x", "shear_rate", "shear_stress", "packing_fraction",
            "inertial_number")
#: predicted profiles that get a model band (``<name>_stderr`` in prediction.nc)
BANDED = COMPARED + ("effective_temperature", "diffusivity")
#: largest no-slip offset |δ| searched (d)
MAX_VELOCITY_OFFSET = 5.0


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


def predict_for_case(dem: xr.Dataset, b: float, drag_model, settings: AnalysisSettings,
                     rheology=None, boundary_layers: BoundaryLayers | None = None) -> xr.Dataset:
    """Predictor at the DEM case's θ, m_H, f_T (its fields' attributes) with H matched to
    the DEM inventory and c = c(φ) at the DEM case's bulk φ (the model's φ(θ) if the DEM has
    no bulk bin); ``rheology``: None (table 2), a Rheology or a fit file's path;
    ``boundary_layers``: measured layers to map the uniform prediction onto
    (:func:`analysis.continuum.with_boundary_layers`; the inventory is kept)."""
    theta_deg, mass_ratio = float(dem.attrs["theta_deg"]), float(dem.attrs["mass_ratio"])
    heavy_fraction = float(dem.attrs["heavy_fraction_total"])
    nominal_height = float(dem.attrs["layer_height_nominal"])
    solid_height = float((dem["packing_fraction"].fillna(0.0) * dem.attrs["bin_width"]).sum())
    first = predict(theta_deg, mass_ratio, heavy_fraction, nominal_height, b=b, c=drag_model,
                    rheology=rheology)
    phi_rheology = float(first.attrs["packing_fraction_value"])
    c_rheology = float(first.attrs["c"])
    phi_dem, _ = bulk_mean_packing_fraction(dem, settings.bulk_exclusion, settings.surface_ratio)
    c_dem = float(drag_model(phi_dem)) if math.isfinite(phi_dem) else c_rheology
    height = solid_height / float(first["packing_fraction"].mean())
    prediction = predict(theta_deg, mass_ratio, heavy_fraction, height, b=b, c=c_dem,
                         rheology=rheology)
    if boundary_layers is not None:
        prediction = with_boundary_layers(prediction, boundary_layers)
    description = getattr(drag_model, "description", str(drag_model))
    prediction.attrs.update({
        "height_source": "DEM inventory: height = integral(phi dy) / phi_model",
        "dem_solid_height": solid_height, "dem_case": str(dem.attrs.get("case", "")),
        "drag_coefficient_model": description,
        "packing_fraction_dem_bulk": phi_dem, "packing_fraction_rheology": phi_rheology,
        "c_at_dem_packing_fraction": c_dem, "c_at_rheology_packing_fraction": c_rheology,
        "drag_coefficient_packing_note": drag_packing_note(phi_dem, c_dem, phi_rheology, c_rheology),
    })
    return prediction


def drag_packing_note(phi_dem, c_dem, phi_rheology, c_rheology) -> str:
    """The two φ and c values of a prediction in words, with their relative difference."""
    if not math.isfinite(phi_dem):
        return (f"c = {c_rheology:.4g} at the table-2 phi = {phi_rheology:.3f} "
                "(the DEM case has no bulk bin)")
    relative = (c_dem - c_rheology) / c_rheology if c_rheology else math.nan
    return (f"c = {c_dem:.4g} at the DEM bulk phi = {phi_dem:.3f} "
            f"(table-2 phi = {phi_rheology:.3f} would give c = {c_rheology:.4g}, "
            f"{100 * relative:+.2g} %)")


def predict_with_band(dem: xr.Dataset, b: float, drag_model, settings: AnalysisSettings,
                      b_replicates=(), drag_replicates=(), rheology=None,
                      boundary_layers: BoundaryLayers | None = None) -> xr.Dataset:
    """:func:`predict_for_case` with the model band: ``<name>_stderr`` for each name of
    :data:`BANDED`, the jackknife error of the prediction over the replicates of b (c held)
    and of the c model (b held), added in quadrature (see the module docstring)."""
    prediction = predict_for_case(dem, b, drag_model, settings, rheology, boundary_layers)
    y = prediction["y"].values

    def spread(replicate_predictions):
        if len(replicate_predictions) < 2:
            return {name: np.zeros(y.size) for name in BANDED}
        return {name: jackknife_stderr([np.interp(y, r["y"].values, r[name].values) for r in replicate_predictions],
                                       axis=0) for name in BANDED}

    b_reps = [float(v) for v in b_replicates if v is not None and math.isfinite(v) and v > 0]
    from_b = spread([predict_for_case(dem, v, drag_model, settings, rheology, boundary_layers)
                     for v in b_reps])
    from_c = spread([predict_for_case(dem, b, model, settings, rheology, boundary_layers)
                     for model in drag_replicates])
    for name in BANDED:
        prediction[f"{name}_stderr"] = ("y", np.sqrt(from_b[name] ** 2 + from_c[name] ** 2), {
            "comment": "model band: jackknife of the prediction over the replicates of the fitted b and c"})
    parts = []
    if len(b_reps) >= 2:
        parts.append(f"{len(b_reps)} jackknife replicates of b")
    if len(drag_replicates) >= 2:
        parts.append(f"{len(drag_replicates)} of c")
    prediction.attrs["band_note"] = (
        "model band from " + " and ".join(parts) if parts else
        "model band zero: no jackknife replicates of b or c (configured values, or fits without blocks)")
    if parts and len(parts) == 1:
        prediction.attrs["band_note"] += ("; c has none (configured or unreplicated)" if len(b_reps) >= 2
                                          else "; b has none (configured or unreplicated)")
    prediction.attrs["band_b_replicates"] = len(b_reps)
    prediction.attrs["band_c_replicates"] = len(drag_replicates)
    return describe(prediction)


def fit_velocity_offset(y, velocity, velocity_stderr, model_y, model_velocity,
                        max_offset: float = MAX_VELOCITY_OFFSET):
    """Shift δ of the no-slip plane: minimise χ²(δ) = Σ_i [(v_i − v_model(y_i − δ))/σ_i]²
    over the given bins (v_model = 0 below its base, no extrapolation above its top).

    ``y``, ``velocity``, ``velocity_stderr``: the DEM bins to fit (bulk); ``model_y``,
    ``model_velocity``: the prediction.  Returns (δ, σ_δ, χ²/ν): σ_δ² = 1/Σ_i (v'_model/σ_i)²,
    inflated by sqrt(χ²/ν) when χ²/ν > 1 (unweighted, from the scatter, without DEM errors).
    NaN without two usable bins.
    """
    y, v, err = (np.asarray(a, dtype=float) for a in (y, velocity, velocity_stderr))
    model_y, model_v = np.asarray(model_y, dtype=float), np.asarray(model_velocity, dtype=float)
    ok = np.isfinite(y) & np.isfinite(v)
    y, v, err = y[ok], v[ok], err[ok]
    if y.size < 2:
        return math.nan, math.nan, math.nan
    weighted = np.isfinite(err) & (err > 0)
    sigma = np.where(weighted, err, np.median(err[weighted]) if weighted.any() else 1.0)

    def model(shifted):
        return np.interp(shifted, model_y, model_v, left=0.0, right=np.nan)

    def chi2(delta):
        r = (v - model(y - delta)) / sigma
        return float(np.sum(np.where(np.isfinite(r), r, 1e6) ** 2))

    grid = np.linspace(-max_offset, max_offset, 201)
    start = grid[int(np.argmin([chi2(d) for d in grid]))]
    step = grid[1] - grid[0]
    best = minimize_scalar(chi2, bounds=(max(start - step, -max_offset), min(start + step, max_offset)),
                           method="bounded", options={"xatol": 1e-8})
    delta = float(best.x)
    slope = np.gradient(model_v, model_y)
    derivative = np.interp(y - delta, model_y, slope, left=0.0, right=np.nan)
    information = float(np.nansum((derivative / sigma) ** 2))
    dof = y.size - 1
    chi2_red = chi2(delta) / dof
    stderr = math.sqrt(1.0 / information) if information > 0 else math.nan
    if not weighted.any() or chi2_red > 1.0:
        stderr *= math.sqrt(chi2_red)
    return delta, stderr, chi2_red


def heavy_centre_of_mass(y, heavy_fraction, packing_fraction, heavy_fraction_error=None,
                         correlated: bool = False) -> tuple[float, float]:
    """y_H = Σ y f φ / Σ f φ over the bins with finite f and φ, and its error from the
    errors of f: bins independent, or (``correlated``) fully correlated, Σ |∂y_H/∂f_i| σ_i.

    >>> y = [0.5, 1.5, 2.5, 3.5]
    >>> heavy_centre_of_mass(y, [1.0, 1.0, 0.0, 0.0], [0.6, 0.6, 0.6, 0.6])[0]
    1.0
    """
    y, f, phi = (np.asarray(v, dtype=float) for v in (y, heavy_fraction, packing_fraction))
    ok = np.isfinite(f) & np.isfinite(phi)
    weight = f[ok] * phi[ok]
    total = weight.sum()
    if total <= 0:
        return math.nan, math.nan
    centre = float(np.sum(y[ok] * weight) / total)
    if heavy_fraction_error is None:
        return centre, math.nan
    err = np.nan_to_num(np.asarray(heavy_fraction_error, dtype=float)[ok])
    gradient = phi[ok] * (y[ok] - centre) / total
    spread = (float(np.sum(np.abs(gradient) * err)) if correlated
              else float(np.sqrt(np.sum((gradient * err) ** 2))))
    return centre, spread


def predicted_centre_of_mass(y, heavy_fraction, packing_fraction, band) -> tuple[float, float]:
    """:func:`heavy_centre_of_mass` of a predicted profile: bins where it is not defined (NaN
    f or φ, above the model's height) hold no heavy particle, and its error is the band taken
    as fully correlated over the bins (an upper bound)."""
    f, phi = np.asarray(heavy_fraction, dtype=float), np.asarray(packing_fraction, dtype=float)
    inside = np.isfinite(f) & np.isfinite(phi)
    return heavy_centre_of_mass(y, np.where(inside, f, 0.0), np.where(inside, phi, 0.0),
                                np.where(inside, band, 0.0), correlated=True)


def weight_fraction_above(packing_fraction, heavy_fraction, mass_ratio: float, bin_width: float) -> np.ndarray:
    """u_i = M(y_i)/M(0) at the bin centres: half the bin's own weight plus the weight of
    every bin above, over the whole layer's, with the weight per bin φ [1 + (m_H − 1) f] Δy
    (ρ_mix of 3.35 times V).  Bins without particles (φ = 0 or NaN) weigh nothing; u is NaN
    there.

    >>> weight_fraction_above([0.6, 0.6], [0.0, 0.0], 3.0, 1.0).tolist()
    [0.75, 0.25]
    >>> weight_fraction_above([0.6, 0.6], [1.0, 0.0], 3.0, 1.0).tolist()
    [0.625, 0.125]
    """
    phi = np.nan_to_num(np.asarray(packing_fraction, dtype=float))
    f = np.nan_to_num(np.asarray(heavy_fraction, dtype=float))
    weight = phi * (1.0 + (float(mass_ratio) - 1.0) * f) * float(bin_width)
    total = weight.sum()
    if not total > 0:
        return np.full(weight.size, np.nan)
    above = np.cumsum(weight[::-1])[::-1] - 0.5 * weight
    return np.where(weight > 0, above / total, np.nan)


def predicted_on_dem_weight(dem: xr.Dataset, prediction: xr.Dataset) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The predicted f and its band at the DEM's weight fraction above each bin (module
    docstring): (u_DEM, f_model(u_DEM), band(u_DEM)).  The model's u is its M(y)/M(0)
    (``mass_above``)."""
    u_dem = weight_fraction_above(dem["packing_fraction"].values, dem["heavy_fraction"].values,
                                  float(dem.attrs.get("mass_ratio", 1.0)), float(dem.attrs["bin_width"]))
    mass = prediction["mass_above"].values
    ok = np.isfinite(mass)
    u_model = mass[ok] / np.max(mass[ok])
    order = np.argsort(u_model)

    def at_dem(values):
        return np.interp(u_dem, u_model[order], np.asarray(values, dtype=float)[ok][order],
                         left=np.nan, right=np.nan)

    band = (at_dem(prediction["heavy_fraction_stderr"].values) if "heavy_fraction_stderr" in prediction
            else np.zeros(u_dem.size))
    return u_dem, at_dem(prediction["heavy_fraction"].values), band


def bulk_metrics(difference, dem_stderr, band, mask) -> dict:
    """RMS, max |·|, RMS/σ (σ² = σ_DEM² + band²) and RMS/σ_DEM of a predicted-minus-DEM
    profile over the bins of ``mask`` where it is finite (bins with σ_DEM = 0 or NaN are
    left out of the normalised ones), and the band's RMS and the bin count."""
    diff, err = np.asarray(difference, dtype=float), np.asarray(dem_stderr, dtype=float)
    band = np.nan_to_num(np.asarray(band, dtype=float))
    ok = np.asarray(mask, dtype=bool) & np.isfinite(diff)
    n = int(ok.sum())
    ok_err = ok & np.isfinite(err) & (err > 0)
    combined = np.sqrt(err**2 + band**2)
    return {
        "rms": float(np.sqrt(np.mean(diff[ok] ** 2))) if n else math.nan,
        "max_abs": float(np.max(np.abs(diff[ok]))) if n else math.nan,
        "band_rms": float(np.sqrt(np.mean(band[ok] ** 2))) if n else math.nan,
        "rms_normalised": (float(np.sqrt(np.mean((diff[ok_err] / combined[ok_err]) ** 2)))
                           if ok_err.any() else math.nan),
        "rms_normalised_dem_only": (float(np.sqrt(np.mean((diff[ok_err] / err[ok_err]) ** 2)))
                                    if ok_err.any() else math.nan),
        "n": n,
    }


def case_diffusivity_slope(dem: xr.Dataset, mask: np.ndarray) -> tuple[float, float]:
    """The case's own b: D = f D_H + (1 − f) D_L (§4.2) fitted as b γ̇ over the bulk bins
    ``mask`` (errors of D from the species' errors); NaN without two usable bins."""
    needed = ("diffusivity_heavy", "diffusivity_light", "shear_rate", "heavy_fraction")
    if any(name not in dem for name in needed):
        return math.nan, math.nan
    f = dem["heavy_fraction"].values
    d_heavy, d_light = dem["diffusivity_heavy"].values, dem["diffusivity_light"].values
    e_heavy = dem["diffusivity_heavy_stderr"].values if "diffusivity_heavy_stderr" in dem else np.zeros_like(f)
    e_light = dem["diffusivity_light_stderr"].values if "diffusivity_light_stderr" in dem else np.zeros_like(f)
    # a species absent from a bin has no D there; its weight is then zero
    d = np.nan_to_num(f * d_heavy) + np.nan_to_num((1 - f) * d_light)
    d = np.where(np.isfinite(d_heavy) | np.isfinite(d_light), d, np.nan)
    err = np.sqrt(np.nan_to_num(f * e_heavy) ** 2 + np.nan_to_num((1 - f) * e_light) ** 2)
    rate = dem["shear_rate"].values
    ok = mask & np.isfinite(d) & np.isfinite(rate) & (err > 0)
    if ok.sum() < 2:
        return math.nan, math.nan
    fit = fit_proportional(rate[ok], d[ok], err[ok])
    return float(fit.slope), float(fit.slope_stderr)


def disagreement_reason(comparison: xr.Dataset) -> str:
    """The numbers that explain a predictor-against-DEM disagreement: which side the
    predictor errs on (heavy centre of mass), the b it used against the case's own D/γ̇,
    c at the DEM's φ, the no-slip offset, and where f's miss lies by composition
    (:func:`analysis.comparison.flow_misses.composition_spread`)."""
    a = comparison.attrs
    parts = []
    dem_y, model_y = (float(comparison[k]) for k in ("dem_heavy_centre_of_mass", "predicted_heavy_centre_of_mass"))
    if math.isfinite(dem_y) and math.isfinite(model_y):
        side = "less" if model_y > dem_y else "more"
        parts.append(f"the predictor is {side} segregated than the DEM (heavy centre of mass "
                     f"{model_y:.3g} against {dem_y:.3g} d)")
    b_case, b_err = float(comparison["case_diffusivity_slope"]), float(comparison["case_diffusivity_slope_stderr"])
    if math.isfinite(b_case):
        parts.append(f"b used {a['b']:.3g} against the case's own D/γ̇ = {b_case:.3g} ± {b_err:.2g} "
                     f"(ratio {a['b'] / b_case:.3g}; T_E = cπηD scales with b)")
    parts.append(f"c used {a['c']:.3g}" + (f" ({a['drag_coefficient_packing_note']})"
                                          if a.get("drag_coefficient_packing_note") else ""))
    delta, delta_err = float(comparison["velocity_offset"]), float(comparison["velocity_offset_stderr"])
    if math.isfinite(delta):
        parts.append(f"no-slip plane of the model {delta:.2g} ± {delta_err:.2g} d above the DEM's y = 0")
    if "rms_normalised_difference_on_dem_weight" in comparison:
        on_weight_y = float(comparison["predicted_heavy_centre_of_mass_on_dem_weight"])
        parts.append(
            "at the DEM's own weight above each bin (f depends on M/M(0) only; this takes the DEM's "
            f"φ(y) out): RMS {float(comparison['rms_difference_on_dem_weight']):.3g}, RMS/σ = "
            f"{float(comparison['rms_normalised_difference_on_dem_weight']):.3g}, heavy centre of mass "
            f"{on_weight_y:.3g} against {dem_y:.3g} d")
    spread = composition_spread(comparison, "heavy_fraction", "f")
    if spread:
        parts.append(spread)
    return "; ".join(parts)


def compare(dem: xr.Dataset, prediction: xr.Dataset, settings: AnalysisSettings) -> xr.Dataset:
    """Prediction at the DEM bins, differences and bulk metrics (``comparison.nc``)."""
    y = dem["y"].values
    mask = bulk_mask(dem, settings.bulk_exclusion, settings.surface_ratio)
    y_model = prediction["y"].values
    out = xr.Dataset(coords={
        "y": ("y", y, {"comment": "DEM bin centres"}), "variable": ("variable", list(COMPARED))})
    out["in_bulk"] = ("y", mask.astype(int))
    metrics = []
    for name in COMPARED:
        if name == "inertial_number":
            value, err = dem_inertial_number(dem)
        else:
            value, err = dem[name].values, dem[f"{name}_stderr"].values
        model = np.interp(y, y_model, prediction[name].values, left=np.nan, right=np.nan)
        band_name = f"{name}_stderr"
        band = (np.interp(y, y_model, prediction[band_name].values, left=np.nan, right=np.nan)
                if band_name in prediction else np.zeros(y.size))
        diff = model - value
        out[f"dem_{name}"] = ("y", value)
        out[f"dem_{name}_stderr"] = ("y", err)
        out[f"predicted_{name}"] = ("y", model)
        out[f"predicted_{name}_stderr"] = ("y", band, {"comment": "model band from the errors of b and c"})
        out[f"difference_{name}"] = ("y", diff)
        metrics.append(bulk_metrics(diff, err, band, mask))
    out["rms_difference"] = ("variable", [m["rms"] for m in metrics])
    out["max_abs_difference"] = ("variable", [m["max_abs"] for m in metrics])
    out["rms_normalised_difference"] = ("variable", [m["rms_normalised"] for m in metrics])
    out["rms_normalised_difference_dem_only"] = ("variable", [m["rms_normalised_dem_only"] for m in metrics])
    out["model_band"] = ("variable", [m["band_rms"] for m in metrics])
    delta, delta_err, delta_chi2 = fit_velocity_offset(
        y[mask], dem["velocity_x"].values[mask], dem["velocity_x_stderr"].values[mask],
        y_model, prediction["velocity_x"].values)
    dem_centre = heavy_centre_of_mass(y, dem["heavy_fraction"].values, dem["packing_fraction"].values,
                                      dem["heavy_fraction_stderr"].values)
    measured_error = float(dem.attrs.get("heavy_centre_of_mass_stderr", math.nan))
    if math.isfinite(measured_error):  # its own segment series (analysis.fields.steady_errors)
        dem_centre = (dem_centre[0], measured_error)
    model_centre = predicted_centre_of_mass(y, out["predicted_heavy_fraction"].values,
                                            out["predicted_packing_fraction"].values,
                                            out["predicted_heavy_fraction_stderr"].values)
    out["dem_heavy_centre_of_mass"] = ((), dem_centre[0])
    out["dem_heavy_centre_of_mass_stderr"] = ((), dem_centre[1], {"comment": (
        "from the segment series of the heavy particles' mean height with its correlation"
        if math.isfinite(measured_error) else "from the f errors of the bins taken as independent")})
    out["predicted_heavy_centre_of_mass"] = ((), model_centre[0])
    out["predicted_heavy_centre_of_mass_stderr"] = ((), model_centre[1], {
        "comment": "model band taken as fully correlated over the bins (an upper bound)"})
    out["difference_heavy_centre_of_mass"] = ((), model_centre[0] - dem_centre[0])
    u_dem, on_weight, on_weight_band = predicted_on_dem_weight(dem, prediction)
    on_weight_metrics = bulk_metrics(on_weight - dem["heavy_fraction"].values,
                                     dem["heavy_fraction_stderr"].values, on_weight_band, mask)
    out["dem_weight_fraction_above"] = ("y", u_dem)
    mass = prediction["mass_above"].values
    u_model = np.interp(y, y_model, mass / mass[0], left=np.nan, right=np.nan)
    out["predicted_weight_fraction_above"] = ("y", u_model)
    out["rms_difference_weight_fraction_above"] = ((), bulk_metrics(u_model - u_dem, np.full(y.size, np.nan),
                                                                    np.zeros(y.size), mask)["rms"])
    out["predicted_heavy_fraction_on_dem_weight"] = ("y", on_weight)
    out["predicted_heavy_fraction_on_dem_weight_stderr"] = ("y", on_weight_band, {
        "comment": "model band from the errors of b and c"})
    out["rms_difference_on_dem_weight"] = ((), on_weight_metrics["rms"])
    out["rms_normalised_difference_on_dem_weight"] = ((), on_weight_metrics["rms_normalised"])
    on_weight_centre = predicted_centre_of_mass(y, on_weight, np.nan_to_num(dem["packing_fraction"].values),
                                                on_weight_band)
    out["predicted_heavy_centre_of_mass_on_dem_weight"] = ((), on_weight_centre[0])
    out["predicted_heavy_centre_of_mass_on_dem_weight_stderr"] = ((), on_weight_centre[1], {
        "comment": "model band taken as fully correlated over the bins (an upper bound)"})
    b_case = case_diffusivity_slope(dem, mask)
    out["case_diffusivity_slope"] = ((), b_case[0])
    out["case_diffusivity_slope_stderr"] = ((), b_case[1])
    out["velocity_offset"] = ((), delta)
    out["velocity_offset_stderr"] = ((), delta_err)
    out["velocity_offset_chi2_reduced"] = ((), delta_chi2)
    out["n_bulk_bins"] = ("variable", [m["n"] for m in metrics])
    out["variable_units"] = ("variable", [reduced_units(n) for n in COMPARED])
    out.attrs.update({
        "title": "Continuum prediction against DEM (section 4.3, figs 15-17)",
        "case": str(dem.attrs.get("case", "")), "theta_deg": float(dem.attrs["theta_deg"]),
        "mass_ratio": float(dem.attrs["mass_ratio"]),
        "heavy_fraction_total": float(dem.attrs.get("heavy_fraction_total", math.nan)),
        "steady_state_status": steady_state_status(dem),
        "b": float(prediction.attrs["b"]), "c": float(prediction.attrs["c"]),
        "drag_coefficient_model": prediction.attrs.get("drag_coefficient_model", ""),
        "drag_coefficient_packing_note": prediction.attrs.get("drag_coefficient_packing_note", ""),
        "band_note": prediction.attrs.get("band_note", "no model band computed"),
        "velocity_offset_note": (
            "no-slip plane of the model at y = delta of the DEM (best v_x(y - delta) over the bulk): "
            f"delta = {delta:.3g} +- {delta_err:.2g} d, chi2/nu = {delta_chi2:.3g}"),
        "prediction_height": float(prediction.attrs["height"]),
        "boundary_layers": prediction.attrs.get("boundary_layers", "none: a uniform layer"),
        "bulk_exclusion": settings.bulk_exclusion,
        "dem_flow_errors": dem_flow_errors(dem),
    })
    return describe(out)


#: how the DEM's v_x, γ̇ and φ errors were made (:mod:`analysis.fields.steady_errors`), for
#: the comparison's verdicts: the segment series with their correlation where the fields
#: hold enough of them, else the spread of the production blocks, which understates them
DEM_FLOW_ERRORS = {
    "segments": "DEM v_x, shear rate and phi errors from their segment series with their correlation",
    "blocks": ("DEM v_x, shear rate and phi errors from the production blocks (no segment series "
               "recorded: they understate, the RMS/sigma is an upper bound)"),
    "borrowed": ("DEM v_x, shear rate and phi errors from the segment series of another run of "
                 "the case ({source}), with their correlation: the error of this run's production "
                 "mean if the two runs sample the same steady flow"),
    "short": ("DEM v_x, shear rate and phi errors from the production blocks ({n} segments "
              "recorded, fewer than the {minimum} their correlation needs: they understate, "
              "the RMS/sigma is an upper bound)"),
}


def dem_flow_errors(dem: xr.Dataset) -> str:
    """Which of :data:`DEM_FLOW_ERRORS` describes the v_x, γ̇ and φ errors of ``dem`` (fields
    after :func:`analysis.fields.steady_errors.with_correlated_composition_errors`)."""
    if "flow_errors_borrowed_from" in dem.attrs:
        return DEM_FLOW_ERRORS["borrowed"].format(source=dem.attrs["flow_errors_borrowed_from"])
    if "flow_error_note" in dem.attrs:
        return DEM_FLOW_ERRORS["segments"]
    if "equilibration_velocity_x" in dem:
        n = int(np.isfinite(dem["equilibration_velocity_x"].values).any(
            axis=tuple(range(1, dem["equilibration_velocity_x"].ndim))).sum())
        if n < MINIMUM_SEGMENTS:
            return DEM_FLOW_ERRORS["short"].format(n=n, minimum=MINIMUM_SEGMENTS)
    return DEM_FLOW_ERRORS["blocks"]
