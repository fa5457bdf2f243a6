"""The measured boundary layers in the predictor (issue 33, point 2): the map keeps every
amount per area, the momentum balance holds on the mapped layer, unit shapes change nothing,
the shapes measured from a flow give that flow's φ(y) back, and a scene whose committed
folder lacks a mixture's base flow is refused before any job."""

from __future__ import annotations

import math
import os

import numpy as np
import pytest
import xarray as xr
import yaml
from conftest import PROJECT
from scipy.integrate import cumulative_trapezoid, trapezoid
from test_rheology_fit import MIXTURE_SCENE

from analysis.continuum import (
    PARTICLE_VOLUME,
    BoundaryLayerError,
    BoundaryLayers,
    predict,
    with_boundary_layers,
)
from analysis.fields.boundary_layers import measure_boundary_layers

#: a base layer 8 % looser at its lowest point and creeping (I at 60 %), a sparse surface
SHAPES = BoundaryLayers(
    base_solid_height=np.array([0.45, 1.4, 2.35, 3.3]), base_packing=np.array([0.92, 0.95, 0.97, 1.0]),
    base_inertial=np.array([0.6, 0.75, 0.9, 1.0]),
    surface_solid_depth=np.array([0.05, 0.5, 1.4, 2.4]), surface_packing=np.array([0.1, 0.8, 0.97, 1.0]),
    surface_inertial=np.array([2.5, 2.5, 1.5, 1.0]), slip_length=0.05, source="synthetic")


def _layered(theta=25.0, mass_ratio=3.0, heavy_fraction=0.5, height=25.0, layers=SHAPES):
    uniform = predict(theta, mass_ratio, heavy_fraction, height, n_points=4001)
    return uniform, with_boundary_layers(uniform, layers)


def test_unit_shapes_change_nothing():
    none = BoundaryLayers(*(np.array([]),) * 6)
    uniform, layered = _layered(layers=none)
    for name in ("heavy_fraction", "packing_fraction", "velocity_x", "shear_rate", "shear_stress"):
        np.testing.assert_allclose(layered[name].values, uniform[name].values, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(layered["y"].values, uniform["y"].values, rtol=1e-12)


def test_the_map_keeps_the_inventories_and_the_momentum_balance():
    """∫φ dy and ∫f φ dy are the uniform layer's (4.4); τ_xy = −sinθ ∫_y^top φ ρ_mix dy on the
    mapped heights (3.32) and P ∝ the same weight (3.33); the layer is taller by the deficit."""
    uniform, layered = _layered()
    y, phi, f = layered["y"].values, layered["packing_fraction"].values, layered["heavy_fraction"].values
    height = float(uniform.attrs["height"])
    phi_uniform = float(uniform.attrs["packing_fraction_value"])
    assert trapezoid(phi, y) == pytest.approx(phi_uniform * height, rel=1e-4)
    assert trapezoid(f * phi, y) == pytest.approx(0.5 * phi_uniform * height, rel=1e-4)
    weight = phi * (1.0 + 2.0 * f) / PARTICLE_VOLUME
    above = trapezoid(weight, y) - cumulative_trapezoid(weight, y, initial=0.0)
    sin_theta = math.sin(math.radians(25.0))
    np.testing.assert_allclose(layered["shear_stress"].values, -sin_theta * above,
                               atol=2e-4 * sin_theta * above[0])
    assert layered.attrs["height"] > height + 0.1
    assert layered.attrs["boundary_layer_top_shift"] == pytest.approx(layered.attrs["height"] - height)


def test_the_velocity_integrates_the_shaped_shear_rate_from_its_slip():
    uniform, layered = _layered()
    y, v, rate = (layered[k].values for k in ("y", "velocity_x", "shear_rate"))
    assert v[0] == pytest.approx(SHAPES.slip_length * rate[0])
    np.testing.assert_allclose(np.gradient(v, y)[5:-5], rate[5:-5], rtol=2e-3, atol=1e-4)
    # the creeping base layer: γ̇ at the base is the shape's 0.6 of the uniform model's
    assert rate[0] == pytest.approx(0.6 * uniform["shear_rate"].values[0], rel=1e-9)
    # above the creeping base layer the flow is slower than the uniform one at the same solid
    i = int(np.searchsorted(uniform["y"].values, 3.3))
    assert v[i] < uniform["velocity_x"].values[i] - 0.05


def test_composition_at_equal_weight_above_is_the_uniform_models():
    """f depends on M/M(0) only (4.2): the map moves f(y) but not f(u)."""
    uniform, layered = _layered()
    u_uniform = uniform["mass_above"].values / uniform["mass_above"].values[0]
    u_layered = layered["mass_above"].values / layered["mass_above"].values[0]
    np.testing.assert_allclose(u_layered, u_uniform, rtol=1e-12)
    np.testing.assert_allclose(layered["heavy_fraction"].values, uniform["heavy_fraction"].values)
    # at equal height the heavy particles sit higher: the base layer holds less solid
    y = np.linspace(1.0, 20.0, 39)
    f_uniform = np.interp(y, uniform["y"].values, uniform["heavy_fraction"].values)
    f_layered = np.interp(y, layered["y"].values, layered["heavy_fraction"].values)
    assert np.all(f_layered >= f_uniform - 1e-12) and np.max(f_layered - f_uniform) > 0.01


def test_a_flow_measured_and_predicted_gives_its_own_packing_back():
    """The shapes of a committed base flow, applied to the uniform layer of its own inventory
    and φ_bulk, reproduce its φ in the bins near the base and below the surface."""
    ds = xr.load_dataset(PROJECT / "reference" / "base" / "theta25_mu0.5" / "fields.nc")
    layers = measure_boundary_layers(ds, 3.0)
    phi = np.nan_to_num(ds["packing_fraction"].values)
    y = ds["y"].values
    from analysis.fields.bulk_region import bulk_mask
    mask = bulk_mask(ds, 3.0)
    phi_b = float(np.mean(phi[mask]))
    solid = float(np.sum(phi) * float(ds.attrs["bin_width"]))
    uniform = predict(25.0, 1.0, 0.0, solid / phi_b, n_points=4001,
                      rheology={"phi_max": phi_b, "phi_min": phi_b - 0.1})
    uniform["packing_fraction"].values[:] = phi_b  # the flow's own bulk φ
    layered = with_boundary_layers(uniform, layers)
    predicted = np.interp(y, layered["y"].values, layered["packing_fraction"].values, right=0.0)
    near = (y < 3.0) | (y > y[mask][-1])
    dense = phi > 0.5 * phi_b
    np.testing.assert_allclose(predicted[near & dense], phi[near & dense], atol=0.02)
    assert np.all(layers.base_packing[:-1] < 1.0)  # the base layer is looser than the bulk
    assert abs(layers.slip_length) < 0.2


def test_measuring_a_synthetic_flow_recovers_its_shapes_and_a_mixtures_local_density():
    y = np.arange(20) + 0.5
    phi = np.full(20, 0.56)
    phi[:3] = [0.50, 0.53, 0.55]
    phi[-2:] = [0.40, 0.05]
    pressure = np.cos(np.radians(25.0)) * np.cumsum((phi / PARTICLE_VOLUME)[::-1])[::-1]
    inertial = np.full(20, 0.3)
    inertial[:3] = [0.15, 0.2, 0.27]
    rate = inertial * np.sqrt(pressure * PARTICLE_VOLUME)
    velocity = 0.02 + cumulative_trapezoid(rate, y, initial=0.0) + rate[0] * (y[0] - 0.0)
    ds = xr.Dataset({"packing_fraction": ("y", phi), "pressure": ("y", pressure),
                     "shear_rate": ("y", rate), "velocity_x": ("y", velocity)},
                    coords={"y": y}, attrs={"bin_width": 1.0, "theta_deg": 25.0, "case": "synthetic"})
    layers = measure_boundary_layers(ds, 3.0)
    np.testing.assert_allclose(layers.base_packing, [0.50 / 0.56, 0.53 / 0.56, 0.55 / 0.56, 1.0])
    np.testing.assert_allclose(layers.base_inertial, [0.5, 0.2 / 0.3, 0.9, 1.0])
    assert layers.base_solid_height[0] == pytest.approx(0.5 * 0.50 / 0.56)
    np.testing.assert_allclose(layers.surface_packing[:2], [0.05 / 0.56, 0.40 / 0.56])
    assert layers.surface_inertial[0] == layers.surface_inertial[1]  # the sparse bin holds
    assert layers.slip_length == pytest.approx(0.02 / rate[0], abs=1e-9)
    # a segregated m_H 3 mixture with the same φ, γ̇ and I: heavy below, light above, so its P
    # carries the local ρ_mix = (1 + 2 f)/V of each bin's weight above (3.32-3.33, 3.42)
    f = np.clip((12.0 - y) / 6.0, 0.0, 1.0)
    relative = 1.0 + 2.0 * f
    pressure_mix = np.cos(np.radians(25.0)) * np.cumsum((relative * phi / PARTICLE_VOLUME)[::-1])[::-1]
    rate_mix = inertial * np.sqrt(pressure_mix * PARTICLE_VOLUME / relative)
    mixture = ds.assign(pressure=("y", pressure_mix), shear_rate=("y", rate_mix),
                        velocity_x=("y", 0.02 + np.cumsum(rate_mix) - 0.5 * rate_mix),
                        heavy_fraction=("y", f))
    mixture.attrs["mass_ratio"] = 3.0
    mixed = measure_boundary_layers(mixture, 3.0)
    np.testing.assert_allclose(mixed.base_inertial, layers.base_inertial, rtol=1e-12)
    np.testing.assert_allclose(mixed.surface_inertial, layers.surface_inertial, rtol=1e-12)
    np.testing.assert_allclose(mixed.base_packing, layers.base_packing, rtol=1e-12)
    assert "m_H 3" in mixed.source
    # read with one species' density the heavy base would seem to creep more than it does
    # (its I low by √3 against a bulk of lighter bins): the shape is not the flow's
    as_one = mixture.drop_vars("heavy_fraction")
    as_one.attrs["mass_ratio"] = 1.0
    assert measure_boundary_layers(as_one, 3.0).base_inertial[0] < 0.8 * layers.base_inertial[0]
    with pytest.raises(BoundaryLayerError, match="without its heavy_fraction"):
        measure_boundary_layers(mixture.drop_vars("heavy_fraction"), 3.0)


def test_bad_shapes_are_refused():
    with pytest.raises(BoundaryLayerError, match="positive"):
        BoundaryLayers(np.array([0.5, 1.5]), np.array([0.9, -1.0]), np.array([1.0, 1.0]),
                       np.array([]), np.array([]), np.array([]))
    with pytest.raises(BoundaryLayerError, match="increasing"):
        BoundaryLayers(np.array([1.5, 0.5]), np.array([0.9, 1.0]), np.array([1.0, 1.0]),
                       np.array([]), np.array([]), np.array([]))
    uniform, layered = _layered()
    with pytest.raises(BoundaryLayerError, match="already"):
        with_boundary_layers(layered, SHAPES)


def test_a_missing_base_flow_in_boundary_layers_from_is_refused_before_any_job(tmp_path):
    from analysis.campaign.config import SCHEMA, SceneError, checked_config

    folder = tmp_path / "base"
    (folder / "theta28_mu0.5").mkdir(parents=True)
    (folder / "theta28_mu0.5" / "fields.nc").write_text("")
    text = MIXTURE_SCENE.replace("RHEOLOGY", "reference/fits/rheology.json").replace(
        "    studies:\n", f"    boundary_layers_from: {os.path.relpath(folder, PROJECT)}\n    studies:\n", 1)
    with pytest.raises(SceneError, match="boundary_layers_from") as error:
        checked_config(yaml.safe_load(text), yaml.safe_load(open(SCHEMA)), SCHEMA)
    assert "theta25_mu0.5" in str(error.value)
    (folder / "theta25_mu0.5").mkdir()
    (folder / "theta25_mu0.5" / "fields.nc").write_text("")
    checked_config(yaml.safe_load(text), yaml.safe_load(open(SCHEMA)), SCHEMA)
