"""What a disagreeing v_x, γ̇ or φ profile is made of (analysis.comparison.flow_misses):
DEM layers built from the predictor with a known miss put in, the reason read back."""

from __future__ import annotations

import numpy as np
import pytest
from test_analysis_observables import _dem_like

from analysis.comparison.flow_misses import (
    by_composition,
    flow_disagreement_reason,
    thirds,
    velocity_parts,
)
from analysis.comparison.steady import compare
from analysis.continuum import predict
from analysis.fields.finished_cases import AnalysisSettings
from analysis.report.headline import comparison_rows

SETTINGS = AnalysisSettings(bulk_exclusion=3.0)
Y_BINS = np.arange(0.5, 20.0, 1.0)


@pytest.fixture(scope="module")
def prediction():
    return predict(25.0, 3.0, 0.5, 20.0, b=0.041, c=3.0)


def _compared(prediction, velocity=None, packing=None):
    """A DEM layer equal to the prediction but for its v_x (``velocity(y, v_model)``, with
    γ̇ = dv_x/dy of it) and φ (``packing(y, φ_model)``), compared with the prediction."""
    dem = _dem_like(prediction, Y_BINS)
    y_model, v_model = prediction["y"].values, prediction["velocity_x"].values
    if velocity is not None:
        fine = np.linspace(y_model[0], y_model[-1], 4001)
        v = velocity(fine, np.interp(fine, y_model, v_model))
        dem["velocity_x"] = ("y", np.interp(Y_BINS, fine, v))
        dem["shear_rate"] = ("y", np.interp(Y_BINS, fine, np.gradient(v, fine)))
    if packing is not None:
        dem["packing_fraction"] = ("y", packing(Y_BINS, dem["packing_fraction"].values))
    return compare(dem, prediction, SETTINGS)


def _row(comp, name):
    return [r for r in comparison_rows([comp]) if r["key"] == f"prediction/{name}/theta25_mH3_fT0.5"][0]


def test_a_slower_base_layer_is_named_and_its_size_read_back(prediction):
    """The DEM's v_x 0.2 (g d)^½ below the model's everywhere above y = 3 d (what a base layer
    that hands up less velocity does): the base part is −0.2, the bulk adds nothing."""
    comp = _compared(prediction, velocity=lambda y, v: v - 0.2 * np.clip(y / 3.0, 0, 1))
    parts = velocity_parts(comp)
    assert parts["base"] == pytest.approx(-0.2, abs=1e-6)
    assert parts["bulk"] == pytest.approx(0.0, abs=1e-6)
    assert parts["base_z"] < -2 and abs(parts["bulk_z"]) < 2
    row = _row(comp, "velocity_x")
    assert row["verdict"] == "disagree"
    assert "slower than the model's" in row["note"] and "miss comes from the base layer;" in row["note"]
    assert "bulk shear rate;" not in row["note"]


def test_a_faster_bulk_shear_rate_is_told_apart_from_the_base(prediction):
    """γ̇ 10 % above the model's from y = 3.5 d up, v_x equal below: the bulk part is
    0.1 [v(y_n) − v(y₀)] and the base part zero; the γ̇ row says faster in every third."""
    y0 = float(Y_BINS[Y_BINS > 3.0][0])
    v0 = float(np.interp(y0, prediction["y"].values, prediction["velocity_x"].values))
    comp = _compared(prediction, velocity=lambda y, v: np.where(y > y0, v0 + 1.1 * (v - v0), v))
    parts = velocity_parts(comp)
    top = float(comp["predicted_velocity_x"].values[comp["in_bulk"].values.astype(bool)][-1])
    assert parts["lowest"] == y0
    assert parts["base"] == pytest.approx(0.0, abs=1e-3)
    assert parts["bulk"] == pytest.approx(0.1 * (top - v0), rel=1e-3)
    note = _row(comp, "velocity_x")["note"]
    assert "miss comes from the bulk shear rate;" in note
    assert "a shift alone does not explain it" in note
    rate = flow_disagreement_reason(comp, "shear_rate")
    assert "faster than the model's" in rate and "the miss lies in every third" in rate


def test_a_shifted_no_slip_plane_is_a_shift(prediction):
    """The DEM's v_x(y) = v_model(y − 0.5): the shift fit finds 0.5 d and says that a shift
    alone reproduces it."""
    y_model, v_model = prediction["y"].values, prediction["velocity_x"].values
    comp = _compared(prediction, velocity=lambda y, v: np.interp(y - 0.5, y_model, v_model, left=0.0))
    assert float(comp["velocity_offset"]) == pytest.approx(0.5, abs=0.01)
    note = _row(comp, "velocity_x")["note"]
    assert "δ = 0.50" in note and "a shift alone reproduces the DEM's v_x" in note


def test_a_looser_surface_layer_is_placed_in_the_upper_third(prediction):
    """φ 0.05 below the model's in the bulk above y = 13 d only: looser on average, and the
    miss in the upper third alone; an agreeing φ row carries no reason."""
    comp = _compared(prediction, packing=lambda y, phi: phi - 0.05 * (y > 13.0))
    parts = thirds(comp, "packing_fraction")
    assert parts["thirds"][2] > 2 > max(parts["thirds"][:2])
    assert parts["mean"] < 0
    row = _row(comp, "packing_fraction")
    assert row["verdict"] == "disagree"
    assert "looser than the model's" in row["note"] and "the miss lies in the upper third" in row["note"]
    assert "disagree because" not in _row(_compared(prediction), "packing_fraction")["note"]


def test_a_faster_mixed_zone_is_told_apart_from_the_pure_layers(prediction):
    """γ̇ 15 % above the model's only where the DEM's f lies between 0.1 and 0.9: the mixed
    zone reads back +15 %, the pure heavy and light layers 0, and the γ̇ row names the mixed
    zone alone."""
    dem = _dem_like(prediction, Y_BINS)
    f = dem["heavy_fraction"].values
    mixed = (f > 0.1) & (f < 0.9)
    dem["shear_rate"] = ("y", dem["shear_rate"].values * np.where(mixed, 1.15, 1.0))
    comp = compare(dem, prediction, SETTINGS)
    groups = by_composition(comp, "shear_rate")
    assert set(groups) == {"pure heavy layer", "mixed zone", "pure light layer"}
    assert groups["mixed zone"][0] == pytest.approx(0.15, rel=1e-6)
    assert groups["mixed zone"][2] == int((mixed & comp["in_bulk"].values.astype(bool)).sum())
    assert groups["pure heavy layer"][0] == pytest.approx(0.0, abs=1e-9)
    assert groups["pure light layer"][0] == pytest.approx(0.0, abs=1e-9)
    row = _row(comp, "shear_rate")
    assert row["verdict"] == "disagree"
    assert "beyond 2σ in the mixed zone" in row["note"] and "mixed zone (0.1 < f < 0.9" in row["note"]
    assert "+15.0 ±" in row["note"]


def test_an_f_miss_in_the_pure_light_layer_is_placed_there_and_adds_up_to_the_row(prediction):
    """The DEM's f raised by 0.03 only where it is below 0.05 (a heavier tail in the light
    layer, which stays below 0.1), with f errors of 0.005: the f row disagrees, its reason puts
    the miss in the pure light layer alone (the mixed zone and the heavy layer 0), and the
    groups' squared RMS/σ, weighted by their bins, add up to the row's."""
    from analysis.comparison.flow_misses import normalised_by_composition

    dem = _dem_like(prediction, Y_BINS)
    f = dem["heavy_fraction"].values.copy()
    raised = np.where(f < 0.05, 0.03, 0.0)
    dem["heavy_fraction"] = ("y", f + raised)
    dem["heavy_fraction_stderr"] = ("y", np.full(f.size, 0.005))
    comp = compare(dem, prediction, SETTINGS)
    groups = normalised_by_composition(comp, "heavy_fraction")
    bulk = comp["in_bulk"].values.astype(bool)
    light = (f + raised <= 0.1) & bulk
    assert groups["pure light layer"][1] == int(light.sum()) and (raised[light] > 0).sum() >= 2
    assert groups["mixed zone"][0] == pytest.approx(0.0, abs=1e-9)
    assert groups["pure heavy layer"][0] == pytest.approx(0.0, abs=1e-9)
    band = np.nan_to_num(comp["predicted_heavy_fraction_stderr"].values)[light]
    expected = np.sqrt(np.mean(raised[light] ** 2 / (0.005 ** 2 + band ** 2)))
    assert groups["pure light layer"][0] == pytest.approx(expected, rel=1e-9)
    assert expected > 2
    total = sum(g[0] ** 2 * g[1] for g in groups.values()) / sum(g[1] for g in groups.values())
    row_value = float(comp["rms_normalised_difference"].sel(variable="heavy_fraction"))
    assert np.sqrt(total) == pytest.approx(row_value, rel=1e-9)
    row = [r for r in comparison_rows([comp]) if r["key"] == "prediction/theta25_mH3_fT0.5"][0]
    assert row["verdict"] == "disagree"
    assert "the miss lies in the pure light layer" in row["note"]
    assert "mixed zone (0.1 < f < 0.9" in row["note"]
