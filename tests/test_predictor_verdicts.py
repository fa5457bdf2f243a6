"""The predictor against each DEM mixture, said in numbers (issue 20, point 5): the heavy
particles' centre of mass, the case's own b, the v_x, γ̇ and φ rows, and the reason given
for a disagreement."""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr
from test_analysis_observables import _dem_like

from analysis.comparison.steady import (
    case_diffusivity_slope,
    compare,
    heavy_centre_of_mass,
    weight_fraction_above,
)
from analysis.continuum import predict
from analysis.fields.finished_cases import AnalysisSettings
from analysis.report.headline import comparison_rows

SETTINGS = AnalysisSettings(bulk_exclusion=3.0)
Y_BINS = np.arange(0.5, 20.0, 1.0)


def _dem(prediction, shift=0.0, b=0.041):
    """The prediction sampled at DEM bins, its f profile moved up by ``shift`` d (a less
    segregated DEM for shift > 0), with species diffusivities D = b γ̇."""
    dem = _dem_like(prediction, Y_BINS)
    f = np.interp(Y_BINS - shift, prediction["y"].values, prediction["heavy_fraction"].values)
    dem["heavy_fraction"] = ("y", f)
    rate = dem["shear_rate"].values
    for species in ("heavy", "light"):
        dem[f"diffusivity_{species}"] = ("y", b * rate)
        dem[f"diffusivity_{species}_stderr"] = ("y", 0.02 * b * rate)
    return dem


def test_the_centre_of_mass_error_matches_a_monte_carlo_of_the_bin_errors():
    rng = np.random.default_rng(3)
    y = np.arange(0.5, 20.0, 1.0)
    f = np.clip(1.0 - y / 20.0, 0, 1)
    phi = np.full(y.size, 0.58)
    err = np.full(y.size, 0.02)
    centre, sigma = heavy_centre_of_mass(y, f, phi, err)
    draws = [heavy_centre_of_mass(y, f + rng.normal(0, err), phi)[0] for _ in range(4000)]
    assert np.std(draws) == pytest.approx(sigma, rel=0.05)
    assert np.mean(draws) == pytest.approx(centre, abs=3 * sigma / np.sqrt(4000) + 1e-3)
    # fully correlated errors: never smaller than independent ones
    assert heavy_centre_of_mass(y, f, phi, err, correlated=True)[1] >= sigma


def test_the_case_own_b_is_recovered_from_its_diffusivities():
    prediction = predict(25.0, 3.0, 0.5, 20.0, b=0.041, c=3.0)
    dem = _dem(prediction, b=0.03)
    mask = (Y_BINS > 3) & (Y_BINS < 17)
    b, err = case_diffusivity_slope(dem, mask)
    assert b == pytest.approx(0.03, rel=1e-6) and err > 0


def test_the_model_itself_agrees_and_a_shifted_dem_disagrees_with_its_reason():
    prediction = predict(25.0, 3.0, 0.5, 20.0, b=0.041, c=3.0)
    same = compare(_dem(prediction), prediction, SETTINGS)
    assert float(same["difference_heavy_centre_of_mass"]) == pytest.approx(0.0, abs=1e-9)
    rows = {r["key"].split("/")[1]: r for r in comparison_rows([same]) if r["key"].count("/") == 2}
    assert rows["heavy_centre_of_mass"]["verdict"] == "agree"
    for name in ("velocity_x", "shear_rate", "packing_fraction"):
        assert rows[name]["verdict"] == "agree", name
    # units as the reader writes them; a dimensionless φ has none (not CF's "1")
    assert rows["velocity_x"]["measured"].split(",")[0].endswith("(g d)^0.5")
    assert rows["packing_fraction"]["measured"].split(",")[0].split()[-1] != "1"
    # the DEM's heavy particles 2 d lower than predicted, with b = 0.02 of its own: the
    # predictor is less segregated, and the note says so with both b
    lower = compare(_dem(prediction, shift=-2.0, b=0.02), prediction, SETTINGS)
    assert float(lower["predicted_heavy_centre_of_mass"]) > float(lower["dem_heavy_centre_of_mass"]) + 0.5
    row = [r for r in comparison_rows([lower]) if r["key"].startswith("prediction/heavy_centre_of_mass")][0]
    assert row["verdict"] == "disagree"
    assert "less segregated" in row["note"] and "0.041" in row["note"] and "0.02" in row["note"]
    f_row = [r for r in comparison_rows([lower]) if r["key"] == "prediction/theta25_mH3_fT0.5"][0]
    assert f_row["verdict"] == "disagree" and "disagree because" in f_row["note"]


def test_a_looser_layer_disagrees_at_equal_heights_and_agrees_at_its_own_weight_above():
    """The predicted f depends on M/M(0) only (4.2 with τ_xy = −sinθ M): a DEM layer that is
    the model's, 10 % looser (φ × 0.9, every height × 1/0.9: the same weight per area),
    disagrees at equal y and agrees at its own weight above each bin."""
    prediction = predict(25.0, 3.0, 0.5, 20.0, b=0.041, c=3.0)
    stretch, width = 1.0 / 0.9, 0.25
    y_bins = np.arange(0.5 * width, 20.0 * stretch, width)
    dem = _dem_like(prediction, y_bins / stretch).assign_coords(y=y_bins)
    dem["packing_fraction"] = dem["packing_fraction"] * 0.9
    dem.attrs["bin_width"] = width
    comp = compare(dem, prediction, SETTINGS)
    i = list(comp["variable"].values).index("heavy_fraction")
    assert comp["rms_normalised_difference"].values[i] > 3.0
    assert float(comp["rms_normalised_difference_on_dem_weight"]) < 0.5
    # the weight fraction above runs from ~1 at the base to ~0 at the surface, monotone
    u = comp["dem_weight_fraction_above"].values
    assert u[0] == pytest.approx(1.0, abs=0.01) and u[-1] == pytest.approx(0.0, abs=0.01)
    assert np.all(np.diff(u) < 0)
    # the heavy centre of mass: off by ~(1/0.9 − 1) of itself at equal y, not on the weight
    dem_y = float(comp["dem_heavy_centre_of_mass"])
    assert abs(float(comp["predicted_heavy_centre_of_mass"]) - dem_y) > 0.5
    assert float(comp["predicted_heavy_centre_of_mass_on_dem_weight"]) == pytest.approx(dem_y, abs=0.05)
    rows = {r["key"]: r for r in comparison_rows([comp])}
    assert rows["prediction/theta25_mH3_fT0.5"]["verdict"] == "disagree"
    assert "weight above" in rows["prediction/theta25_mH3_fT0.5"]["note"]
    assert rows["prediction/on_dem_weight/theta25_mH3_fT0.5"]["verdict"] == "agree"


def test_the_weight_fraction_above_counts_a_heavy_particle_m_h_times():
    # three equal bins, heavy (m_H = 4) in the lowest: weights 4, 1, 1 of 6
    u = weight_fraction_above([0.5, 0.5, 0.5], [1.0, 0.0, 0.0], 4.0, 1.0)
    assert u.tolist() == pytest.approx([(2 + 2) / 6, (1 + 0.5) / 6, 0.5 / 6])
    # an empty bin above the surface weighs nothing and has no u
    assert np.isnan(weight_fraction_above([0.5, 0.0], [0.0, np.nan], 3.0, 1.0)[1])


def test_the_rows_of_a_one_sided_mixture_are_not_certified():
    prediction = predict(25.0, 3.0, 0.5, 20.0, b=0.041, c=3.0)
    dem = _dem(prediction)
    dem.attrs["steady_state_status"] = "steady_one_sided"
    rows = comparison_rows([compare(dem, prediction, SETTINGS)])
    assert {r["verdict"] for r in rows} == {"not certified"}


def test_every_new_comparison_variable_is_described():
    prediction = predict(25.0, 3.0, 0.5, 20.0, b=0.041, c=3.0)
    comp = compare(_dem(prediction), prediction, SETTINGS)
    for name in ("dem_heavy_centre_of_mass", "predicted_heavy_centre_of_mass_stderr",
                 "difference_heavy_centre_of_mass", "case_diffusivity_slope",
                 "dem_weight_fraction_above", "predicted_heavy_fraction_on_dem_weight_stderr",
                 "rms_normalised_difference_on_dem_weight",
                 "predicted_heavy_centre_of_mass_on_dem_weight"):
        assert comp[name].attrs.get("long_name"), name
    assert isinstance(comp, xr.Dataset)


def test_the_flow_rows_say_which_dem_errors_their_verdict_rests_on():
    """A mixture whose fields hold no segment series of the flow has block errors for v_x,
    γ̇ and φ, which understate: its rows say so; one with them says its errors count their
    correlation (analysis.fields.steady_errors writes flow_error_note)."""
    prediction = predict(25.0, 3.0, 0.5, 20.0, b=0.041, c=3.0)
    blocks = compare(_dem(prediction), prediction, SETTINGS)
    recorded = _dem(prediction)
    recorded.attrs["flow_error_note"] = "v_x, shear rate and phi errors from the last 100 segments"
    segments = compare(recorded, prediction, SETTINGS)
    for comp, words in ((blocks, "from the production blocks"), (segments, "from their segment series")):
        rows = [r for r in comparison_rows([comp]) if r["key"].split("/")[1] in
                ("velocity_x", "shear_rate", "packing_fraction")]
        assert len(rows) == 3 and all(words in r["note"] for r in rows)
    assert "understate" in blocks.attrs["dem_flow_errors"]
