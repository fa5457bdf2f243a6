"""Analytic checks of the observables behind the report: free surface and bulk, buoyancy,
segregation check, predictor-vs-DEM metrics, error against run time, verdicts."""

import math

import numpy as np
import pytest
import xarray as xr

from analysis.buoyancy import case_buoyancy
from analysis.bulk_region import bulk_limits, free_surface_height
from analysis.finished_cases import AnalysisSettings
from analysis.coefficients import coefficients_document
from analysis.comparison import compare
from analysis.continuum import predict
from analysis.convergence import target_time
from analysis.drag import DragCoefficientModel
from analysis.report.headline import AGREE, DISAGREE, INCONCLUSIVE, INSUFFICIENT, drag_rows, sign_verdict, verdict
from analysis.report.paper import digit_uncertainty
from analysis.segregation_check import case_check, segregation_gradient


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
    check = case_check(profile, AnalysisSettings())
    assert float(check["theory_slope"]) == pytest.approx(expected * 2.0)  # slope in 1/T_E
    assert float(check["slope_ratio"]) == pytest.approx(1.0, abs=0.03)
    # a mixture that is not segregated (f uniform) gives no usable bin
    flat = profile.copy()
    flat["heavy_fraction"] = flat["heavy_fraction"] * 0 + 0.5
    assert float(case_check(flat, AnalysisSettings())["fitted_slope"]) == pytest.approx(0.0, abs=1e-9)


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
