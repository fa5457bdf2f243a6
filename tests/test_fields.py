"""Field code against imposed profiles and naive references."""

import numpy as np
import pytest

from analysis.core.contact import PARTICLE_VOLUME
from analysis.core.netcdf import write_netcdf_atomic
from analysis.fields.block_average import block_mean_and_stderr, jackknife
from analysis.fields.profiles import (
    ContactForceAccumulator,
    FluctuationAccumulator,
    build_fields,
    trim_empty_bins,
)

EDGES = np.arange(11, dtype=float)
Y = 0.5 * (EDGES[1:] + EDGES[:-1])


def synthetic_blocks(n_blocks=4, shear_rate=0.7, noise=0.0, seed=0):
    rng = np.random.default_rng(seed)
    n = len(Y)
    density = np.full((n_blocks, n), 1.1)
    heavy = np.full((n_blocks, n), 0.3)
    velocity = shear_rate * Y[None, :] + noise * rng.standard_normal((n_blocks, n))
    stress = np.zeros((n_blocks, 4, n))
    bin_volume = 36.0
    tau = -0.4 * (10.0 - Y)  # paper sign, linear in depth
    stress[:, 3] = -tau * bin_volume  # LAMMPS Cauchy S_xy summed over the bin
    stress[:, 1] = -0.9 * (10.0 - Y) * bin_volume
    stress[:, 0] = stress[:, 2] = stress[:, 1]
    return {
        "number_density": density, "number_density_heavy": heavy,
        "number_density_light": density - heavy, "velocity_x": velocity,
        "velocity_x_heavy": velocity, "velocity_x_light": velocity, "stress_sum": stress,
    }, bin_volume, tau


def test_imposed_linear_shear_profile_is_recovered_exactly():
    blocks, volume, tau = synthetic_blocks()
    ds = build_fields(EDGES, volume, 3.0, blocks)
    np.testing.assert_allclose(ds["shear_rate"], 0.7, rtol=1e-12)
    np.testing.assert_allclose(ds["shear_rate_stderr"], 0.0, atol=1e-12)
    np.testing.assert_allclose(ds["velocity_x"], 0.7 * Y, rtol=1e-12)
    np.testing.assert_allclose(ds["shear_stress"], tau, rtol=1e-12)
    np.testing.assert_allclose(ds["viscosity"], np.abs(tau) / 0.7, rtol=1e-12)
    np.testing.assert_allclose(ds["packing_fraction"], 1.1 * PARTICLE_VOLUME, rtol=1e-12)
    np.testing.assert_allclose(ds["heavy_fraction"], 0.3 / 1.1, rtol=1e-12)
    np.testing.assert_allclose(ds["pressure"], 0.9 * (10 - Y), rtol=1e-12)
    np.testing.assert_allclose(ds["normal_stress_yy"], -0.9 * (10 - Y), rtol=1e-12)
    for name in ("shear_rate", "viscosity", "heavy_fraction", "packing_fraction"):
        assert ds[name].attrs["units"] and ds[name].attrs["long_name"]
        assert ds[name].attrs["ancillary_variables"] == f"{name}_stderr"


def test_noisy_blocks_give_consistent_errors():
    estimates, errors = [], []
    for seed in range(200):
        blocks, volume, _ = synthetic_blocks(n_blocks=5, noise=0.05, seed=seed)
        ds = build_fields(EDGES, volume, 3.0, blocks)
        estimates.append(ds["velocity_x"].values[4])
        errors.append(ds["velocity_x_stderr"].values[4])
    spread = np.std(estimates, ddof=1)
    assert np.mean(errors) == pytest.approx(spread, rel=0.2)
    assert np.mean(estimates) == pytest.approx(0.7 * Y[4], abs=3 * spread / np.sqrt(200))


def test_block_stderr_and_jackknife_agree_for_a_linear_function():
    rng = np.random.default_rng(1)
    values = rng.normal(2.0, 0.3, size=(8, 3))
    mean, err = block_mean_and_stderr(values)
    jk, jk_err = jackknife(lambda a: 2.0 * a, {"a": values})
    np.testing.assert_allclose(jk, 2 * mean)
    np.testing.assert_allclose(jk_err, 2 * err, rtol=1e-10)


def test_fluctuation_about_a_linear_profile_is_not_counted_as_temperature():
    edges = np.array([0.0, 1.0, 2.0])
    acc = FluctuationAccumulator(edges, n_blocks=1)
    rng = np.random.default_rng(2)
    y = rng.uniform(0, 2, 20000)
    species = rng.integers(0, 2, y.size)
    v = np.column_stack([0.3 + 2.0 * y, np.zeros_like(y), np.zeros_like(y)])
    acc.add_sample(y, v, species, 0)
    mean_square, counts = acc.mean_square_fluctuation()
    np.testing.assert_allclose(mean_square, 0.0, atol=1e-9)  # pure shear: no fluctuation
    sigma = np.array([0.1, 0.2])  # per-species fluctuation amplitude per component
    acc = FluctuationAccumulator(edges, n_blocks=1)
    noise = rng.standard_normal((y.size, 3)) * sigma[species][:, None]
    acc.add_sample(y, v + noise, species, 0)
    mean_square, counts = acc.mean_square_fluctuation()
    np.testing.assert_allclose(mean_square[0, 0], 3 * 0.1**2, rtol=0.05)
    np.testing.assert_allclose(mean_square[0, 1], 3 * 0.2**2, rtol=0.05)
    assert counts.sum() == y.size


def test_fluctuation_moments_against_naive_per_bin_regression():
    edges = np.array([0.0, 1.0, 2.0, 3.0])
    rng = np.random.default_rng(3)
    y = rng.uniform(0, 3, 300)
    species = rng.integers(0, 2, y.size)
    v = rng.standard_normal((y.size, 3)) + y[:, None]
    acc = FluctuationAccumulator(edges, 1)
    acc.add_sample(y[:150], v[:150], species[:150], 0)
    acc.add_sample(y[150:], v[150:], species[150:], 0)
    fast, _ = acc.mean_square_fluctuation()
    for k in range(3):
        inside = (y >= edges[k]) & (y < edges[k + 1])
        residual = np.zeros((inside.sum(), 3))
        for c in range(3):
            slope, intercept = np.polyfit(y[inside], v[inside, c], 1)
            residual[:, c] = v[inside, c] - (intercept + slope * y[inside])
        for s in (0, 1):
            mask = species[inside] == s
            naive = np.mean(np.sum(residual[mask] ** 2, axis=1))
            assert fast[0, s, k] == pytest.approx(naive, rel=1e-9)


def test_contact_force_accumulator_means_per_bin():
    acc = ContactForceAccumulator(np.array([0.0, 1.0, 2.0]), 2)
    acc.add_sample(np.array([0.5, 0.5, 1.5]), np.array([1.0, 3.0, 5.0]), np.zeros(3), 0)
    acc.add_sample(np.array([0.5]), np.array([4.0]), np.array([1.0]), 1)
    normal, tangential = acc.block_means()
    np.testing.assert_allclose(normal[0], [2.0, 5.0])
    assert normal[1, 0] == 4.0 and np.isnan(normal[1, 1])
    assert tangential[1, 0] == 1.0


def test_empty_bins_are_trimmed_and_writes_are_atomic(tmp_path):
    blocks, volume, _ = synthetic_blocks()
    blocks["number_density"][:, 8:] = 0.0
    ds = trim_empty_bins(build_fields(EDGES, volume, 3.0, blocks))
    assert ds.sizes["y"] == 8
    path = tmp_path / "fields.nc"
    write_netcdf_atomic(ds, path)
    assert path.exists() and not list(tmp_path.glob(".*tmp*"))


def test_stored_blocks_rebuild_the_same_fields_and_prefixes():
    blocks, volume, _ = synthetic_blocks(n_blocks=4, noise=0.05, seed=7)
    from analysis.fields.profiles import rebuild_fields
    ds = build_fields(EDGES, volume, 3.0, blocks, store_blocks=True)
    again = rebuild_fields(ds)
    np.testing.assert_allclose(again["velocity_x"], ds["velocity_x"])
    np.testing.assert_allclose(again["viscosity_stderr"], ds["viscosity_stderr"])
    first_two = rebuild_fields(ds, slice(0, 2))
    np.testing.assert_allclose(first_two["velocity_x"], blocks["velocity_x"][:2].mean(axis=0))


def test_a_strain_window_refits_only_the_diffusivities_and_travels_with_the_blocks():
    from analysis.fields.finished_cases import AnalysisSettings
    from analysis.fields.profiles import (
        DIFFUSIVITY_VARIABLES,
        rebuild_fields,
        with_msd_strain_window,
    )

    blocks, volume, _ = synthetic_blocks(n_blocks=4)
    velocity = 0.02 * Y[None, :] ** 2 + np.zeros((4, 1))  # γ̇ = 0.04 y: 0.02 ... 0.38
    for key in ("velocity_x", "velocity_x_heavy", "velocity_x_light"):
        blocks[key] = velocity
    lag = np.arange(81) * 0.05
    rate = 0.04 * Y
    caged = 0.05 + 2 * 0.04 * rate * np.maximum(lag[:, None] - 0.3 / rate, 0.0)  # (lag, y), D = 0.04 γ̇
    blocks["msd"] = np.broadcast_to(caged, (4, 2) + caged.shape).copy()
    ds = build_fields(EDGES, volume, 3.0, blocks, lag_times=lag, msd_fit_start=0.25, store_blocks=True)
    out = with_msd_strain_window(ds, (0.5, 1.5))
    d = out["diffusivity_light"].values
    fitted = np.isfinite(d)
    assert fitted.sum() >= 5 and not fitted[0]  # the slowest bins have no strain 0.5 by lag 4
    np.testing.assert_allclose(d[fitted] / rate[fitted], 0.04, rtol=1e-9)  # D = b γ̇ exactly
    assert np.nanmax(np.abs(ds["diffusivity_light"].values[fitted] / rate[fitted] - 0.04)) > 0.004  # time window
    for name in ds.data_vars:
        if name not in DIFFUSIVITY_VARIABLES:
            assert out[name].equals(ds[name]), name
    assert list(out.attrs["msd_strain_window"]) == [0.5, 1.5] and "msd_strain_window" not in ds.attrs
    replicate = rebuild_fields(out, [0, 1, 2])  # a jackknife replicate keeps the window
    np.testing.assert_allclose(replicate["diffusivity_light"].values, d, equal_nan=True)
    assert with_msd_strain_window(ds, None) is ds
    with pytest.raises(ValueError, match="min < max"):
        AnalysisSettings(msd_strain_window=(1.0, 1.0))
