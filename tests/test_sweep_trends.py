"""The mixed zone (0.1 < f < 0.9) and the paper's statements on trends along the sweeps
(§4.2, §5) on synthetic mixtures with known answers."""

from __future__ import annotations

import math

import numpy as np
import pytest
import xarray as xr

from analysis.fields.finished_cases import AnalysisSettings
from analysis.fields.mixed_zone import mixed_zone
from analysis.report.headline.common import AGREE, DISAGREE, INSUFFICIENT
from analysis.report.headline.trends import trend_rows

SETTINGS = AnalysisSettings(bulk_exclusion=3.0)
Y = np.arange(0.5, 30.0, 1.0)


def tanh_profile(y, centre, width):
    return 0.5 * (1 - np.tanh((y - centre) / width))


def test_the_mixed_zone_of_a_tanh_profile_and_its_error():
    y = np.arange(0.05, 25.0, 0.1)
    width, df = 1.5, 0.01
    zone = mixed_zone(y, tanh_profile(y, 12.0, width), np.full(y.size, df))
    assert zone.bounded
    assert zone.thickness == pytest.approx(2 * width * math.atanh(0.8), rel=1e-3)
    assert zone.lower == pytest.approx(12.0 - width * math.atanh(0.8), abs=2e-3)
    # δy = δf / |f'| at each edge, |f'| = 0.5 (1 - 0.8²) / w there (the bins' secant: within
    # 10 %); the two in quadrature
    assert zone.stderr == pytest.approx(math.sqrt(2) * df * width / 0.18, rel=0.1)
    # a mixture not fully segregated at its base: the zone reaches it, a lower bound only
    partial = mixed_zone(y, 0.8 * tanh_profile(y, 12.0, width), np.zeros(y.size))
    assert not partial.bounded and partial.lower == y[0]
    with pytest.raises(ValueError, match="fewer than two bins"):
        mixed_zone([1.0], [0.5], [0.0])


def mixture(theta, mass_ratio, width, phi, diffusivity, viscosity, status="steady"):
    """A mixture's fields: f(y) a tanh of ``width`` centred at 10 d in a 20 d layer, bulk φ,
    D (both species) and η uniform, errors 1 %."""
    inside = Y < 20
    f = np.where(inside, tanh_profile(Y, 10.0, width), np.nan)

    def field(value):
        return np.where(inside, value, np.nan)

    data = {"heavy_fraction": f, "heavy_fraction_stderr": field(0.005),
            "packing_fraction": np.where(inside, phi, 0.0),
            "packing_fraction_stderr": field(0.01 * phi)}
    for name, value in (("diffusivity_heavy", diffusivity), ("diffusivity_light", diffusivity),
                        ("viscosity", viscosity)):
        data[name] = field(value)
        data[f"{name}_stderr"] = field(0.01 * value)
    return xr.Dataset({k: ("y", v) for k, v in data.items()}, coords={"y": Y},
                      attrs={"study": "mixture", "steady_state_status": status,
                             "theta_deg": theta, "mass_ratio": mass_ratio,
                             "heavy_fraction_total": 0.5,
                             "case": f"theta{theta:g}_mH{mass_ratio:g}_fT0.5"})


SWEEPS = [{"theta_deg": [24.0, 26.0, 28.0], "mass_ratio": [3.0], "heavy_fraction": [0.5]},
          {"theta_deg": [25.0], "mass_ratio": [1.5, 2.0, 3.0], "heavy_fraction": [0.5]}]


def rows_by_key(fields):
    return {r["key"]: r for r in trend_rows(fields, None, SETTINGS, SWEEPS)}


def test_the_papers_theta_trends_agree_where_the_synthetic_flow_follows_them():
    # mixed zones of 4.4-8.8 d in 1 d bins, as measured (5.9 d at 25°, 7.5 d at 28°)
    fields = [mixture(24, 3, 2.0, 0.57, 0.02, 2.0), mixture(26, 3, 3.0, 0.55, 0.03, 1.5),
              mixture(28, 3, 4.0, 0.53, 0.04, 1.0), mixture(25, 3, 2.4, 0.56, 0.025, 1.8)]
    rows = rows_by_key(fields)
    for key in ("trend/theta_deg/mixed_zone_thickness", "trend/theta_deg/packing_fraction",
                "trend/theta_deg/diffusivity"):
        assert rows[key]["verdict"] == AGREE, rows[key]
    # the slope of the mixed zone: 2 atanh(0.8) per unit of width, width +0.5 per degree
    slope = float(rows["trend/theta_deg/mixed_zone_thickness"]["measured"].split()[1])
    assert slope == pytest.approx(0.5 * 2 * math.atanh(0.8), rel=0.05)
    # no temperature table: no T_E trend, said so
    assert rows["trend/theta_deg/effective_temperature"]["verdict"] == INSUFFICIENT


def test_a_mixed_zone_that_thins_with_theta_disagrees_and_one_mixture_is_not_a_trend():
    fields = [mixture(24, 3, 2.0, 0.55, 0.03, 1.5), mixture(28, 3, 1.0, 0.55, 0.03, 1.5)]
    rows = rows_by_key(fields)
    assert rows["trend/theta_deg/mixed_zone_thickness"]["verdict"] == DISAGREE
    # equal φ at both θ: "falls" is neither shown nor refuted
    assert rows["trend/theta_deg/packing_fraction"]["verdict"] == "inconclusive"
    # a not-certified mixture does not count
    fields = [mixture(24, 3, 2.0, 0.55, 0.03, 1.5),
              mixture(28, 3, 1.0, 0.55, 0.03, 1.5, status="steady_one_sided")]
    assert rows_by_key(fields)["trend/theta_deg/mixed_zone_thickness"]["verdict"] == INSUFFICIENT


def test_unchanged_with_the_mass_ratio_agrees_within_errors_and_not_beyond():
    same = [mixture(25, m, 1.0, 0.56, 0.025, 1.0 + m) for m in (1.5, 2.0, 3.0)]
    rows = rows_by_key(same)
    assert rows["trend/mass_ratio/diffusivity"]["verdict"] == AGREE
    assert rows["trend/mass_ratio/packing_fraction"]["verdict"] == AGREE
    assert rows["trend/mass_ratio/viscosity"]["verdict"] == AGREE  # rises with m_H
    changing = [mixture(25, m, 1.0, 0.56, 0.01 * m, 2.0) for m in (1.5, 2.0, 3.0)]
    assert rows_by_key(changing)["trend/mass_ratio/diffusivity"]["verdict"] == DISAGREE


def test_temperature_ratio_per_case_both_ways():
    """T_E/T_K of each certified mixture against 'one to two orders of magnitude': the
    3-component T_K gives the verdict, the per-component one (3 times the ratio) is stated."""
    from analysis.report.headline.mixtures import temperature_case_rows

    ratio = np.array([[6.0, 6.0, 6.0, np.nan], [20.0, 20.0, 20.0, 20.0], [50.0, 50.0, 50.0, 50.0]])
    table = xr.Dataset(
        {"temperature_ratio": (("case", "y"), ratio),
         "in_bulk": (("case", "y"), np.array([[1, 1, 1, 1], [0, 1, 1, 0], [1, 1, 1, 1]], float)),
         "steady_state_status": ("case", ["steady", "steady", "steady_one_sided"])},
        coords={"case": ["fast", "slow", "uncertified"], "y": [0.5, 1.5, 2.5, 3.5]})
    rows = {r["key"]: r for r in temperature_case_rows(table)}
    assert set(rows) == {"temperature_ratio/fast", "temperature_ratio/slow"}
    assert rows["temperature_ratio/fast"]["verdict"] == DISAGREE  # 6 < 10
    assert "per component 18" in rows["temperature_ratio/fast"]["measured"]
    assert rows["temperature_ratio/fast"]["note"].endswith("with T_K per component: agree")
    assert rows["temperature_ratio/slow"]["verdict"] == AGREE
    assert "2 bulk bins" in rows["temperature_ratio/slow"]["note"]


def test_species_ratio_per_inclination_recovers_each_slope():
    from analysis.fits.diffusivity_fit import species_ratio_by_inclination

    rng = np.random.default_rng(5)
    light = rng.uniform(0.01, 0.04, 12)
    ratio = np.r_[np.ones(6), np.full(6, 1.2)]
    table = xr.Dataset({
        "pair_diffusivity_light": ("pair", light),
        "pair_diffusivity_light_stderr": ("pair", 1e-4 * np.ones(12)),
        "pair_diffusivity_heavy": ("pair", ratio * light),
        "pair_diffusivity_heavy_stderr": ("pair", 1e-4 * np.ones(12)),
        "pair_case": ("pair", ["a"] * 6 + ["b"] * 6),
        "pair_theta_deg": ("pair", [25.0] * 6 + [28.0] * 6)})
    by_theta = species_ratio_by_inclination(table)
    assert [e["theta_deg"] for e in by_theta] == [25.0, 28.0]
    assert by_theta[0]["ratio"] == pytest.approx(1.0) and by_theta[1]["ratio"] == pytest.approx(1.2)
    assert by_theta[1]["cases"] == "b: 6" and by_theta[1]["n_points"] == 6
    assert species_ratio_by_inclination(table.drop_vars("pair_theta_deg")) == []
