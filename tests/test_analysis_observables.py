"""Analytic checks of the observables behind the report: free surface and bulk, buoyancy,
segregation check, predictor-vs-DEM metrics, error against run time, verdicts."""

import math

import numpy as np
import pytest
import xarray as xr

from analysis.comparison.steady import (
    compare,
    fit_velocity_offset,
    predict_for_case,
    predict_with_band,
)
from analysis.continuum import predict
from analysis.core.paper import digit_uncertainty
from analysis.fields.bulk_region import bulk_limits, free_surface_height
from analysis.fields.finished_cases import AnalysisSettings
from analysis.fits.buoyancy import case_buoyancy
from analysis.fits.coefficients import coefficients_document
from analysis.fits.drag import DragCoefficientModel
from analysis.fits.error_against_run_time import target_time
from analysis.fits.segregation_check import case_check, segregation_gradient
from analysis.report.headline import (
    AGREE,
    DISAGREE,
    INCONCLUSIVE,
    INSUFFICIENT,
    NOT_SIMULATED,
    drag_rows,
    not_measured_line,
    sign_verdict,
    split_measured,
    verdict,
)
from analysis.report.html import headline_html


def test_free_surface_is_where_phi_falls_below_half_its_bulk_value():
    y = np.arange(0.5, 14.0, 1.0)
    phi = np.where(y < 10, 0.56, 0.0)
    phi[10] = 0.14  # y = 10.5
    # φ crosses 0.28 between y = 9.5 (0.56) and 10.5 (0.14): at 9.5 + 0.28/0.42
    assert free_surface_height(y, phi) == pytest.approx(9.5 + 0.28 / 0.42)
    ds = xr.Dataset({"packing_fraction": ("y", phi)}, coords={"y": y})
    lower, upper = bulk_limits(ds, 3.0)
    assert lower == 3.0 and upper == pytest.approx(9.5 + 0.28 / 0.42 - 3.0)


def test_buoyancy_of_a_balanced_layer_is_cos_theta():
    y = np.arange(0.5, 12.0, 1.0)
    theta = 27.0
    cos = math.cos(math.radians(theta))
    n = np.where(y < 10, 1.07, 0.0)
    ds = xr.Dataset({
        "packing_fraction": ("y", n * math.pi / 6), "number_density": ("y", n),
        "contact_force_y": ("y", np.full(y.size, cos)), "contact_force_y_stderr": ("y", np.full(y.size, 0.01)),
        "contact_force_y_normal": ("y", np.full(y.size, 0.97 * cos)),
        "contact_force_y_normal_stderr": ("y", np.full(y.size, 0.01)),
        "contact_force_y_tangential": ("y", np.full(y.size, 0.03 * cos)),
        "contact_force_y_tangential_stderr": ("y", np.full(y.size, 0.01)),
    }, coords={"y": y})
    ds.attrs.update(theta_deg=theta, friction=0.5, case="theta27_mu0.5", steady_state_status="steady")
    row = case_buoyancy(ds, AnalysisSettings(bulk_exclusion=2.0))
    assert row["total"] == pytest.approx(1.0)
    assert row["normal"] == pytest.approx(0.97)
    assert row["tangential"] == pytest.approx(0.03)
    assert row["total_stderr"] < 0.01 / cos  # bins averaged


def _segregated_profile(mass_ratio=3.0, theta=25.0, temperature=2.0, limit=0.05):
    """f(y) solving eq. 3.29 exactly for a constant T_E: logit f linear in y."""
    y = np.arange(0.5, 20.0, 0.5)
    k = (mass_ratio - 1) * math.cos(math.radians(theta)) / temperature
    f = 1 / (1 + np.exp(k * (y - 10.0)))
    ds = xr.Dataset({
        "heavy_fraction": ("y", f), "heavy_fraction_stderr": ("y", np.full(y.size, 1e-3)),
        "effective_temperature": ("y", np.full(y.size, temperature)),
        "effective_temperature_stderr": ("y", np.full(y.size, 0.02)),
        "in_bulk": ("y", ((y > 3) & (y < 17)).astype(int)),
        "theta_deg": ((), theta), "mass_ratio": ((), mass_ratio),
    }, coords={"y": y})
    return ds, -k


def test_segregation_check_recovers_the_theory_slope_for_an_exact_profile():
    profile, expected = _segregated_profile()
    g, _ = segregation_gradient(profile["y"].values, profile["heavy_fraction"].values,
                                profile["heavy_fraction_stderr"].values)
    inside = (profile["heavy_fraction"] > 0.05) & (profile["heavy_fraction"] < 0.95)
    # central differences of a logistic: exact up to O(Δy² k²)
    assert np.allclose(g[inside.values], expected, rtol=0.03)
    # a measured error of df/dy (bins moving together) replaces the independent propagation
    f = profile["heavy_fraction"].values
    _, independent = segregation_gradient(profile["y"].values, f, profile["heavy_fraction_stderr"].values)
    _, measured = segregation_gradient(profile["y"].values, f, profile["heavy_fraction_stderr"].values,
                                       np.full(f.size, 0.05))
    q = f * (1 - f)
    denominator_part = np.abs(g * (1 - 2 * f) / q * 1e-3)
    ok = inside.values
    assert np.allclose(measured[ok], np.hypot(0.05 / q[ok], denominator_part[ok]))
    assert np.all(measured[ok] > independent[ok])
    check = case_check(profile, AnalysisSettings())
    assert float(check["theory_slope"]) == pytest.approx(expected * 2.0)  # slope in 1/T_E
    assert float(check["slope_ratio"]) == pytest.approx(1.0, abs=0.03)
    # a mixture that is not segregated (f uniform) gives no usable bin
    flat = profile.copy()
    flat["heavy_fraction"] = flat["heavy_fraction"] * 0 + 0.5
    assert float(case_check(flat, AnalysisSettings())["fitted_slope"]) == pytest.approx(0.0, abs=1e-9)


def test_the_slope_error_from_c_is_the_spread_of_the_replicates_c():
    """The slope of [f(1−f)]⁻¹df/dy against 1/T_E is proportional to c (T_E = cπηD): with
    jackknife replicates c_j = c (1 + ε_j) in every bin the refitted slopes are s (1 + ε_j),
    so the error from c is s times the jackknife error of ε; the fit's own error is unchanged
    and the two add in quadrature.  Replicates equal to c give no error from c."""
    profile, _ = _segregated_profile()
    plain = case_check(profile, AnalysisSettings())
    assert "slope_ratio_drag_stderr" not in plain  # no replicates: statistical error only
    rng = np.random.default_rng(11)
    eps = 0.05 * rng.standard_normal(12)
    c = np.full(profile["y"].size, 3.0)
    with_c = profile.assign(drag_coefficient=("y", c),
                            drag_coefficient_replicate=(("drag_replicate", "y"), c * (1 + eps[:, None])))
    check = case_check(with_c, AnalysisSettings())
    ratio = float(check["slope_ratio"])
    n = eps.size
    expected = ratio * np.sqrt((n - 1) / n * np.sum((eps - eps.mean()) ** 2))
    assert float(check["slope_ratio_drag_stderr"]) == pytest.approx(expected, rel=1e-6)
    assert float(check["slope_ratio_stderr"]) == pytest.approx(float(plain["slope_ratio_stderr"]))
    assert float(check["slope_ratio_total_stderr"]) == pytest.approx(
        np.hypot(float(plain["slope_ratio_stderr"]), expected))
    same = profile.assign(drag_coefficient=("y", c),
                          drag_coefficient_replicate=(("drag_replicate", "y"), np.tile(c, (5, 1))))
    assert float(case_check(same, AnalysisSettings())["slope_ratio_drag_stderr"]) == pytest.approx(0.0, abs=1e-12)


def _dem_like(prediction, y_bins, offset_f=0.0):
    """A fields-like Dataset sampled from a prediction (plus an offset of f)."""
    data = {}
    for name in ("heavy_fraction", "velocity_x", "shear_rate", "shear_stress", "packing_fraction", "pressure"):
        values = np.interp(y_bins, prediction["y"].values, prediction[name].values)
        if name == "heavy_fraction":
            values = values + offset_f
        data[name] = ("y", values)
        data[f"{name}_stderr"] = ("y", np.full(y_bins.size, 0.01))
    ds = xr.Dataset(data, coords={"y": y_bins})
    ds.attrs.update(case="theta25_mH3_fT0.5", theta_deg=25.0, mass_ratio=3.0,
                    heavy_fraction_total=0.5, steady_state_status="steady", bin_width=1.0)
    return ds


def test_comparison_metrics_vanish_for_the_model_itself_and_measure_an_offset():
    prediction = predict(25.0, 3.0, 0.5, 20.0, b=0.041, c=3.0)
    y_bins = np.arange(0.5, 20.0, 1.0)
    same = compare(_dem_like(prediction, y_bins), prediction, AnalysisSettings(bulk_exclusion=3.0))
    rms = dict(zip(same["variable"].values, same["rms_difference"].values))
    for name in ("heavy_fraction", "velocity_x", "shear_rate", "shear_stress", "packing_fraction"):
        assert rms[name] == pytest.approx(0.0, abs=1e-12)
    shifted = compare(_dem_like(prediction, y_bins, offset_f=0.1), prediction, AnalysisSettings(bulk_exclusion=3.0))
    i = list(shifted["variable"].values).index("heavy_fraction")
    assert shifted["rms_difference"].values[i] == pytest.approx(0.1)
    assert shifted["max_abs_difference"].values[i] == pytest.approx(0.1)
    assert shifted["rms_normalised_difference"].values[i] == pytest.approx(10.0)
    for name in shifted.data_vars:
        assert shifted[name].attrs.get("long_name"), name
    # the DEM's centre-of-mass error: from the bins' f errors as independent, or its own
    # segment series' error where the fields carry one (analysis.fields.steady_errors)
    from_bins = float(same["dem_heavy_centre_of_mass_stderr"])
    assert from_bins > 0 and "independent" in same["dem_heavy_centre_of_mass_stderr"].attrs["comment"]
    dem = _dem_like(prediction, y_bins)
    dem.attrs["heavy_centre_of_mass_stderr"] = 7 * from_bins
    measured = compare(dem, prediction, AnalysisSettings(bulk_exclusion=3.0))
    assert float(measured["dem_heavy_centre_of_mass_stderr"]) == pytest.approx(7 * from_bins)
    assert float(measured["dem_heavy_centre_of_mass"]) == pytest.approx(float(same["dem_heavy_centre_of_mass"]))


def test_target_time_from_an_inverse_square_root_law():
    t = np.array([10.0, 20.0, 40.0, 80.0])
    amplitude, needed = target_time(t, 0.5 / np.sqrt(t), 0.02)
    assert amplitude == pytest.approx(0.5)
    assert needed == pytest.approx((0.5 / 0.02) ** 2)
    assert math.isnan(target_time(t, np.full(4, np.nan), 0.02)[1])


def test_verdicts():
    assert digit_uncertainty("0.041") == pytest.approx(0.0005)
    assert digit_uncertainty("3") == pytest.approx(0.5)
    assert verdict(0.040, 0.001, 0.041, 0.0005) == AGREE
    assert verdict(0.030, 0.001, 0.041, 0.0005) == DISAGREE
    assert verdict(float("nan"), 0.001, 0.041, 0.0005) == INSUFFICIENT
    assert verdict(0.04, float("nan"), 0.041, 0.0005) == INSUFFICIENT
    assert sign_verdict(-5.0, 1.0, -1) == AGREE
    assert sign_verdict(5.0, 1.0, -1) == DISAGREE
    assert sign_verdict(-1.0, 1.0, -1) == INCONCLUSIVE


def test_scene_without_tracers_uses_the_configured_c_and_says_so():
    settings = AnalysisSettings(drag_coefficient=2.5)
    doc = coefficients_document("notracers", settings, diffusivity=None, drag=None)
    assert doc["c"] == [] and doc["c_of_phi"] is None
    assert "no tracer study" in doc["c_source"]
    model = DragCoefficientModel(doc)
    assert model(0.55) == 2.5 and model.kind == "configured c"
    assert "configured c = 2.5" in doc["c_model"]
    assert doc["b"] is None and doc["b_used"] == settings.diffusivity_slope
    rows = drag_rows(doc, None)
    assert rows[0]["verdict"] == INSUFFICIENT and "no tracer study" in rows[0]["note"]


# ----------------------------------------------------------------------------- headline: only what is measured
def _headline_row(quantity, measured, verdict_text, note=""):
    return {"quantity": quantity, "paper": "1", "measured": measured, "verdict": verdict_text,
            "note": note, "section": "s"}


def test_headline_keeps_rows_with_a_verdict_and_lists_the_rest_with_their_reason():
    rows = [_headline_row("F_b at 23°", NOT_SIMULATED, INSUFFICIENT, "scene has no base case here"),
            _headline_row("F_b at 25°", "1.02 ± 0.03", INSUFFICIENT, "base flow not_converged"),
            _headline_row("F_b at 27°", NOT_SIMULATED, INSUFFICIENT),
            _headline_row("b", "0.0400 ± 0.0010", AGREE),
            _headline_row("φ range over θ", "one inclination only", INSUFFICIENT)]
    shown, left_out = split_measured(rows)
    assert [r["quantity"] for r in shown] == ["b"]
    assert [r["quantity"] for r in left_out] == ["F_b at 23°", "F_b at 25°", "F_b at 27°", "φ range over θ"]
    assert left_out[1]["reason"] == "base flow not_converged; measured 1.02 ± 0.03, not compared"
    assert not_measured_line(left_out) == (
        "Not measured by this scene: F_b at 23°, F_b at 27° (not simulated); "
        "F_b at 25° (base flow not_converged; measured 1.02 ± 0.03, not compared); "
        "φ range over θ (one inclination only)")
    assert not_measured_line([]) == ""
    page = headline_html("s", rows, {"b_used": 0.041, "b_source": "x", "c_model": "y"}, [])
    assert page.count("<tr class='agree'>") == 1 and INSUFFICIENT not in page.split("id='not-measured'")[0]
    assert "Not measured by this scene: F_b at 23°, F_b at 27° (not simulated)" in page


# ----------------------------------------------------------------------------- predictor: band, φ, offset
def _dem_case(prediction, y_bins, shift=0.0, phi=None, noise=0.0, rng=None):
    """Fields-like DEM case sampled from a prediction, v_x shifted by ``shift`` (v(y - shift))."""
    dem = _dem_like(prediction, y_bins)
    v = np.interp(y_bins - shift, prediction["y"].values, prediction["velocity_x"].values, left=0.0)
    if noise:
        v = v + rng.normal(0, noise, y_bins.size)
    dem["velocity_x"] = ("y", v)
    dem["velocity_x_stderr"] = ("y", np.full(y_bins.size, noise or 0.01))
    if phi is not None:
        dem["packing_fraction"] = ("y", np.where(y_bins < prediction.attrs["height"], phi, 0.0))
    dem.attrs["layer_height_nominal"] = float(prediction.attrs["height"])
    return dem


def _fitted_drag_model():
    return DragCoefficientModel({"c": [{"theta_deg": 23.0, "packing_fraction": 0.50, "c": 3.5},
                                       {"theta_deg": 27.0, "packing_fraction": 0.62, "c": 2.9}],
                                 "c_of_phi": {"intercept": 6.0, "slope": -5.0}})


def test_c_is_evaluated_at_the_dem_bulk_packing_fraction():
    settings = AnalysisSettings(bulk_exclusion=3.0)
    model = _fitted_drag_model()
    reference = predict(25.0, 3.0, 0.5, 20.0, b=0.041, c=3.0)
    dem = _dem_case(reference, np.arange(0.5, 20.0, 1.0), phi=0.55)
    prediction = predict_for_case(dem, 0.041, model, settings)
    a = prediction.attrs
    assert a["packing_fraction_dem_bulk"] == pytest.approx(0.55)
    assert a["packing_fraction_rheology"] == pytest.approx(float(reference.attrs["packing_fraction_value"]))
    assert a["c"] == pytest.approx(6.0 - 5.0 * 0.55) == pytest.approx(a["c_at_dem_packing_fraction"])
    assert a["c_at_rheology_packing_fraction"] == pytest.approx(6.0 - 5.0 * a["packing_fraction_rheology"])
    assert "DEM bulk phi = 0.550" in a["drag_coefficient_packing_note"]


def test_prediction_band_is_zero_for_equal_replicates_and_grows_with_their_spread():
    settings = AnalysisSettings(bulk_exclusion=3.0)
    reference = predict(25.0, 3.0, 0.5, 20.0, b=0.041, c=3.0)
    dem = _dem_case(reference, np.arange(0.5, 20.0, 1.0))
    model = DragCoefficientModel({"c_configured": 3.0})
    none = predict_with_band(dem, 0.041, model, settings)
    assert np.all(none["heavy_fraction_stderr"].values == 0) and "zero" in none.attrs["band_note"]
    equal = predict_with_band(dem, 0.041, model, settings, b_replicates=[0.041] * 6)
    assert np.max(np.abs(equal["heavy_fraction_stderr"].values)) < 1e-12
    spread = np.array([-1, 1, -1, 1, -1, 1], dtype=float)
    small = predict_with_band(dem, 0.041, model, settings, b_replicates=0.041 + 0.0005 * spread)
    large = predict_with_band(dem, 0.041, model, settings, b_replicates=0.041 + 0.001 * spread)
    band_small, band_large = small["heavy_fraction_stderr"].values, large["heavy_fraction_stderr"].values
    assert np.max(band_small) > 1e-3
    inner = band_small > 1e-4
    assert np.allclose(band_large[inner] / band_small[inner], 2.0, rtol=0.05)  # linear in the spread
    # φ and I are uniform constants of the rheology (3.34, 3.41): no band; v_x feels b through
    # the composition (ρ_mix), less than f does
    for name in ("packing_fraction", "inertial_number"):
        assert np.max(np.abs(small[f"{name}_stderr"].values)) < 1e-12, name
    assert 0 < np.max(small["velocity_x_stderr"].values) < 0.1 * np.max(small["velocity_x"].values)
    # c replicates add to it in quadrature
    c_models = [DragCoefficientModel({"c": [{"theta_deg": 25.0, "packing_fraction": 0.56, "c": c}]})
                for c in 3.0 + 0.05 * spread]
    both = predict_with_band(dem, 0.041, model, settings, b_replicates=0.041 + 0.0005 * spread,
                             drag_replicates=c_models)
    only_c = predict_with_band(dem, 0.041, model, settings, drag_replicates=c_models)
    np.testing.assert_allclose(both["heavy_fraction_stderr"].values ** 2,
                               band_small ** 2 + only_c["heavy_fraction_stderr"].values ** 2, atol=1e-12)
    # the comparison divides by the combined error: a model band shrinks RMS/σ
    comparison = compare(dem.assign(heavy_fraction=dem["heavy_fraction"] + 0.02), large, settings)
    i = list(comparison["variable"].values).index("heavy_fraction")
    assert comparison["rms_normalised_difference"].values[i] < comparison["rms_normalised_difference_dem_only"].values[i]
    assert comparison["rms_normalised_difference_dem_only"].values[i] == pytest.approx(2.0)
    assert comparison["model_band"].values[i] > 0


def test_velocity_offset_fit_recovers_a_known_shift():
    rng = np.random.default_rng(1)
    settings = AnalysisSettings(bulk_exclusion=3.0)
    prediction = predict(25.0, 3.0, 0.5, 20.0, b=0.041, c=3.0)
    y_bins = np.arange(0.5, 20.0, 1.0)
    for true_shift in (0.0, 0.7, -0.4):
        dem = _dem_case(prediction, y_bins, shift=true_shift, noise=0.02, rng=rng)
        delta, err, chi2 = fit_velocity_offset(y_bins, dem["velocity_x"].values, dem["velocity_x_stderr"].values,
                                               prediction["y"].values, prediction["velocity_x"].values)
        assert abs(delta - true_shift) < 4 * err, (true_shift, delta, err)
        assert 0 < err < 0.05 and 0.2 < chi2 < 3.0
        comparison = compare(dem, prediction, settings)
        assert float(comparison["velocity_offset"]) == pytest.approx(true_shift, abs=4 * float(comparison["velocity_offset_stderr"]))
        assert comparison["velocity_offset"].attrs["long_name"].startswith("offset delta")
    exact = _dem_case(prediction, y_bins, shift=0.7)
    delta, _, _ = fit_velocity_offset(y_bins[3:16], exact["velocity_x"].values[3:16], np.full(13, 0.01),
                                      prediction["y"].values, prediction["velocity_x"].values)
    assert delta == pytest.approx(0.7, abs=1e-4)


def test_a_layer_ordered_into_planes_is_flagged_in_the_case_table_and_the_headline():
    """φ oscillating from bin to bin in the bulk (an ordered, layered flow) is flagged;
    a smooth disordered profile with the same mean is not."""
    from analysis.fields.finished_cases import case_table

    y = np.arange(0.5, 26.0, 1.0)
    smooth = np.where(y < 25, 0.58, 0.1) + np.where(y < 25, 0.004 * np.sin(y), 0)
    layered = np.where(y < 25, 0.58 + 0.07 * np.cos(np.pi * y * 1.17), 0.1)

    def case(name, phi):
        return xr.Dataset({"packing_fraction": ("y", phi)}, coords={"y": y},
                          attrs={"study": "mixture", "case": name, "steady_state_status": "steady"})

    rows = case_table([case("smooth", smooth), case("layered", layered)])
    assert rows[0]["bulk_packing_variation"] < 0.01 and not rows[0]["layered"]
    assert rows[1]["bulk_packing_variation"] > 0.05 and rows[1]["layered"]
    page = headline_html("s", [], {"b_used": 0.041, "b_source": "x", "c_model": "y"},
                         [case("smooth", smooth), case("layered", layered)])
    assert "Layered (ordered) flow suspected:</b> mixture/layered" in page and "mixture/smooth" not in page


def test_the_segregation_check_gives_the_c_that_puts_a_mixture_on_the_line():
    """T_E computed with a c 25 % too large (1/T_E 25 % too small, the slope ratio 1.25):
    the implied c is the true one, c_used / 1.25, with the slope ratio's relative error."""
    profile, _ = _segregated_profile()
    true_c = 2.4
    used = np.full(profile["y"].size, true_c * 1.25)
    scaled = profile.assign(drag_coefficient=("y", used),
                            effective_temperature=profile["effective_temperature"] * 1.25,
                            effective_temperature_stderr=profile["effective_temperature_stderr"] * 1.25)
    check = case_check(scaled, AnalysisSettings())
    assert float(check["slope_ratio"]) == pytest.approx(1.25, rel=0.03)
    assert float(check["drag_coefficient_used"]) == pytest.approx(3.0)
    assert float(check["drag_coefficient_implied"]) == pytest.approx(true_c * 1.25 / float(check["slope_ratio"]))
    assert float(check["drag_coefficient_implied"]) == pytest.approx(true_c, rel=0.03)
    rel = float(check["slope_ratio_stderr"]) / float(check["slope_ratio"])
    assert float(check["drag_coefficient_implied_stderr"]) / float(check["drag_coefficient_implied"]) == pytest.approx(rel)
