"""Tests of analysis.continuum: steady predictor (§3.3, §4.3, table 5) and evolve (3.21)."""

from __future__ import annotations

import contextlib
import math
import subprocess
import sys
import warnings

import numpy as np
import pytest
import xarray as xr
from scipy.integrate import cumulative_trapezoid, simpson
from scipy.special import expit

from analysis.continuum import evolve, flowing_range, predict, segregation_flux
from analysis.continuum.__main__ import main as cli_main

V = math.pi / 6.0
PHI_MAX, PHI_MIN, I0 = 0.59, 0.44, 0.434
MU_S, MU_M, A = math.tan(math.radians(20.16)), math.tan(math.radians(37.65)), 2.0 / 30.0
VARIABLES = [
    "heavy_fraction",
    "packing_fraction",
    "inertial_number",
    "shear_stress",
    "pressure",
    "shear_rate",
    "velocity_x",
    "viscosity",
    "diffusivity",
    "effective_temperature",
]


def table2_constants(theta_deg):
    """(3.40), (3.41), (3.34) written out independently of the package."""
    t = math.tan(math.radians(theta_deg))
    mu = t / (1 - A * t)
    inertial = I0 * (mu - MU_S) / (MU_M - mu)
    phi = PHI_MAX - (PHI_MAX - PHI_MIN) * inertial
    return mu, inertial, phi


@contextlib.contextmanager
def strict():
    """Turn warnings (numpy overflow / invalid value / divide by zero) into errors."""
    with warnings.catch_warnings(), np.errstate(over="raise", invalid="raise", divide="raise"):
        warnings.simplefilter("error")
        yield


# --------------------------------------------------------------------------------------
# naive, literal implementation of table 5 (independent of the production solver)
# --------------------------------------------------------------------------------------
def naive_table5(theta_deg, m, fT, H, b=0.041, c=3.0, n=8001, tol=1e-12):
    """Fixed-point iteration on f (steps 4-7 of table 5) on a uniform grid with trapezoid
    integrals; the α search (step 8) is a bisection on ln α instead of Δα = 0.1 steps."""
    mu, inertial, phi = table2_constants(theta_deg)
    th = math.radians(theta_deg)
    y = np.linspace(0.0, H, n)
    f = np.full(n, fT)

    def mass_above(f):
        rho = (f * m + 1 - f) / V
        integrand = (phi * rho)[::-1]
        return cumulative_trapezoid(integrand, y[::-1] * -1.0, initial=0.0)[::-1]

    for _ in range(500):
        M = mass_above(f)
        tau = -math.sin(th) * M
        k = np.empty(n)
        k[:-1] = (m - 1) * math.cos(th) / (b * c * math.pi * np.abs(tau[:-1]))
        K = np.empty(n)
        K[:-1] = cumulative_trapezoid(k[:-1], y[:-1], initial=0.0)
        K[-1] = np.inf if m > 1 else -np.inf  # |τ| = 0 at the free surface

        def inventory(log_alpha):
            return np.trapezoid(expit(log_alpha - K), y) / H

        lo, hi = (-60.0, 60.0 + K[-2]) if m > 1 else (-60.0 + K[-2], 60.0)
        for _ in range(200):
            mid = 0.5 * (lo + hi)
            if inventory(mid) < fT:
                lo = mid
            else:
                hi = mid
        f_new = expit(0.5 * (lo + hi) - K)
        change = np.max(np.abs(f_new - f))
        f = f_new
        if change < tol:
            break
    M = mass_above(f)
    rho = (f * m + 1 - f) / V
    P = math.cos(th) * (1 - A * math.tan(th)) * M
    gamma = inertial * np.sqrt(P / rho)
    v = cumulative_trapezoid(gamma, y, initial=0.0)
    return y, f, -math.sin(th) * M, P, gamma, v


# --------------------------------------------------------------------------------------
# analytic limits
# --------------------------------------------------------------------------------------
@pytest.mark.parametrize("theta", [21.0, 25.0, 29.0, 33.0])
def test_pure_light_layer_is_bagnold(theta):
    H = 25.0
    ds = predict(theta, 3.0, 0.0, H, n_points=201)
    y = ds.y.values
    mu, inertial, phi = table2_constants(theta)
    th = math.radians(theta)
    cP = math.cos(th) * (1 - A * math.tan(th))
    np.testing.assert_array_equal(ds.heavy_fraction.values, 0.0)
    np.testing.assert_allclose(ds.packing_fraction.values, phi, rtol=1e-14)
    np.testing.assert_allclose(ds.inertial_number.values, inertial, rtol=1e-13)
    tau_exact = -math.sin(th) * phi * (1 / V) * (H - y)
    np.testing.assert_allclose(ds.shear_stress.values, tau_exact, rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(ds.pressure.values, cP * phi / V * (H - y), rtol=1e-13, atol=1e-13)
    # Bagnold: v = (2/3) I sqrt(phi cosθ (1 - a tanθ)) [H^1.5 - (H - y)^1.5]
    v_exact = (2 / 3) * inertial * math.sqrt(phi * cP) * (H**1.5 - (H - y) ** 1.5)
    np.testing.assert_allclose(ds.velocity_x.values, v_exact, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(
        ds.shear_rate.values, inertial * np.sqrt(cP * phi * (H - y)), rtol=1e-12, atol=1e-13
    )
    assert ds.attrs["inventory_error"] == 0.0


def test_pure_heavy_layer_and_density_independence_of_bagnold_profile():
    """f_T = 1: stresses scale with m_H, the velocity does not (γ̇ = I sqrt(P/ρ))."""
    light = predict(25, 1.0, 0.0, 20, n_points=101)
    heavy = predict(25, 7.0, 1.0, 20, n_points=101)
    np.testing.assert_array_equal(heavy.heavy_fraction.values, 1.0)
    np.testing.assert_allclose(heavy.shear_stress.values, 7.0 * light.shear_stress.values, rtol=1e-14)
    np.testing.assert_allclose(heavy.velocity_x.values, light.velocity_x.values, rtol=1e-14)


@pytest.mark.parametrize("fT", [0.0, 0.3, 1.0])
def test_equal_masses_do_not_segregate(fT):
    ds = predict(27, 1.0, fT, 30)
    assert np.all(ds.heavy_fraction.values == fT)
    assert ds.attrs["inventory_error"] == 0.0


def test_nearly_equal_masses_are_continuous_with_m1():
    ds = predict(25, 1.0 + 1e-9, 0.4, 25)
    f = ds.heavy_fraction.values
    assert np.max(np.abs(f[:-1] - 0.4)) < 1e-6


def test_profile_depends_on_y_over_H_only_and_velocity_scales_as_H_to_1_5():
    s = np.linspace(0, 1, 301)
    a = predict(26, 2.5, 0.4, 10.0, y=10.0 * s)
    b = predict(26, 2.5, 0.4, 40.0, y=40.0 * s)
    np.testing.assert_allclose(a.heavy_fraction.values, b.heavy_fraction.values, atol=1e-12)
    np.testing.assert_allclose(b.velocity_x.values, 8.0 * a.velocity_x.values, rtol=1e-11, atol=1e-12)


def test_species_swap_symmetry_for_mass_ratio_below_one():
    """m_H < 1: the 'heavy' species rises; the solution is the m_H -> 1/m_H, f -> 1 - f
    solution, with stresses in units of the other mass."""
    a = predict(25, 0.25, 0.3, 25, n_points=501)
    b = predict(25, 4.0, 0.7, 25, n_points=501)
    np.testing.assert_allclose(a.heavy_fraction.values, 1 - b.heavy_fraction.values, atol=1e-12)
    np.testing.assert_allclose(4.0 * a.shear_stress.values, b.shear_stress.values, rtol=1e-11, atol=1e-11)
    np.testing.assert_allclose(a.velocity_x.values, b.velocity_x.values, rtol=1e-11, atol=1e-12)
    assert np.all(np.diff(a.heavy_fraction.values) >= 0)
    assert a.heavy_fraction.values[-1] == 1.0
    assert "rises" in a.attrs["notes"]


# --------------------------------------------------------------------------------------
# inventory, monotonicity, flux (3.15), internal consistency
# --------------------------------------------------------------------------------------
CASES = [
    (25.0, 3.0, 0.5, 25.0),
    (22.0, 1.01, 0.5, 20.0),
    (24.0, 1.5, 0.2, 30.0),
    (28.0, 20.0, 0.5, 25.0),
    (25.0, 100.0, 0.5, 25.0),
    (25.0, 3.0, 1e-3, 25.0),
    (25.0, 3.0, 0.999, 25.0),
    (31.0, 2.0, 0.7, 15.0),
]


@pytest.mark.parametrize("case", CASES)
def test_inventory_monotonicity_and_finiteness(case):
    theta, m, fT, H = case
    with strict():
        ds = predict(theta, m, fT, H)
    f = ds.heavy_fraction.values
    for name in VARIABLES:
        assert np.all(np.isfinite(ds[name].values)), name
    assert ds.attrs["inventory_error"] < 1e-12
    assert np.all(np.diff(f) <= 0), "f must decrease upwards for m_H > 1"
    assert f[-1] == 0.0 and 0.0 < f[0] < 1.0
    assert np.all((f >= 0) & (f <= 1))
    assert ds.shear_stress.values[-1] == 0.0 and np.all(ds.shear_stress.values[:-1] < 0)


@pytest.mark.parametrize("case", [(25.0, 3.0, 0.5, 25.0), (24.0, 1.5, 0.2, 30.0), (25.0, 3.0, 1e-3, 25.0)])
def test_inventory_by_independent_quadrature(case):
    """(1/H) ∫ f dy = f_T to 1e-8, integrating the returned profile on a fine grid."""
    theta, m, fT, H = case
    ds = predict(theta, m, fT, H, n_points=40001)
    inv = simpson(ds.heavy_fraction.values, x=ds.y.values) / H
    assert abs(inv - fT) < 1e-10
    assert abs(inv - fT) / fT < 1e-8


def test_segregation_flux_expression_3_15():
    f = np.linspace(0, 1, 101)
    j = segregation_flux(f, 3.0, 25.0, viscosity=2.0)
    assert j[0] == 0.0 and j[-1] == 0.0
    np.testing.assert_allclose(j, j[::-1], rtol=1e-12, atol=1e-15)  # f <-> 1 - f
    assert np.all(j[1:-1] < 0)  # heavy particles move down
    np.testing.assert_array_equal(segregation_flux(f, 1.0, 25.0, viscosity=2.0), 0.0)
    # antisymmetric in (m_H - 1), ∝ 1/(c π η), value at f = 1/2
    np.testing.assert_allclose(segregation_flux(f, -1.0, 25.0, 2.0), -j, rtol=1e-12)
    expected = 0.25 * 2.0 * (-math.cos(math.radians(25))) / (3.0 * math.pi * 2.0)
    assert math.isclose(float(segregation_flux(0.5, 3.0, 25.0, 2.0)), expected, rel_tol=1e-14)


@pytest.mark.parametrize("case", [(25.0, 3.0, 0.5, 25.0), (23.0, 1.5, 0.3, 20.0)])
def test_steady_profile_has_zero_net_flux_and_consistent_fields(case):
    """j^H (3.15 with the returned viscosity) + j^D (3.20 with the returned diffusivity)
    vanishes; γ̇ = dv/dy; η = |τ|/γ̇; T_E = c π η D."""
    theta, m, fT, H = case
    ds = predict(theta, m, fT, H, n_points=20001)
    y = ds.y.values
    f = ds.heavy_fraction.values
    eta = ds.viscosity.values
    D = ds.diffusivity.values
    inner = slice(10, -2000)  # away from the free surface, where γ̇ ∝ (H - y)^1/2
    dfdy = np.gradient(f, y)
    jH = segregation_flux(f[:-1], m, theta, eta[:-1])  # η = 0 at the surface itself
    jD = -D[:-1] * dfdy[:-1]
    scale = np.max(np.abs(jH[inner]))
    assert np.max(np.abs((jH + jD)[inner])) < 1e-6 * scale
    np.testing.assert_allclose(np.gradient(ds.velocity_x.values, y)[inner], ds.shear_rate.values[inner], rtol=1e-6)
    np.testing.assert_allclose(
        (eta * ds.shear_rate.values)[:-1], np.abs(ds.shear_stress.values)[:-1], rtol=1e-12
    )
    np.testing.assert_allclose(
        ds.effective_temperature.values, 3.0 * math.pi * eta * D, rtol=1e-12, atol=1e-14
    )


@pytest.mark.parametrize(
    "case",
    [(25.0, 3.0, 0.5, 25.0), (23.0, 2.0, 0.3, 20.0), (28.0, 1.5, 0.7, 30.0), (25.0, 0.5, 0.5, 20.0)],
)
def test_against_naive_table5(case):
    theta, m, fT, H = case
    y, f, tau, P, gamma, v = naive_table5(theta, m, fT, H)
    ds = predict(theta, m, fT, H, y=y)
    # the naive solver's own O(Δy²) trapezoid error at Δy ≈ 3e-3 is ≲ 4e-8 in f
    assert np.max(np.abs(ds.heavy_fraction.values - f)) < 1e-7
    np.testing.assert_allclose(ds.shear_stress.values, tau, rtol=1e-7, atol=1e-8)
    np.testing.assert_allclose(ds.pressure.values, P, rtol=1e-7, atol=1e-8)
    np.testing.assert_allclose(ds.shear_rate.values[:-1], gamma[:-1], rtol=1e-7)
    np.testing.assert_allclose(ds.velocity_x.values, v, rtol=2e-6, atol=1e-8)


def test_naive_table5_converges_to_the_production_solution():
    """Refining the naive grid 4x cuts its distance to predict() ~16x (second order):
    the production solution is the grid limit of table 5."""
    errs = []
    for n in (1001, 4001):
        y, f, *_ = naive_table5(25.0, 3.0, 0.5, 25.0, n=n)
        errs.append(np.max(np.abs(predict(25.0, 3.0, 0.5, 25.0, y=y).heavy_fraction.values - f)))
    assert errs[1] < errs[0] / 12


def test_free_surface_is_finite_arbitrarily_close_to_H():
    H = 25.0
    y = np.concatenate([np.linspace(0, H - 1e-3, 200), H - np.logspace(-4, -14, 30), [H]])
    for m in (1.01, 3.0, 100.0):
        with strict():
            ds = predict(25, m, 0.5, H, y=y)
        f = ds.heavy_fraction.values
        assert np.all(np.isfinite(f)) and np.all(np.diff(f) <= 0) and f[-1] == 0.0
        for name in VARIABLES:
            assert np.all(np.isfinite(ds[name].values)), (m, name)


@pytest.mark.parametrize("m", [1.01, 1.1, 2.0, 5.0, 20.0, 100.0])
def test_mass_ratio_sweep(m):
    with strict():
        ds = predict(25, m, 0.5, 25)
    f = ds.heavy_fraction.values
    assert ds.attrs["inventory_error"] < 1e-12
    assert np.all(np.diff(f) <= 0)
    # stronger segregation for larger m_H: base fraction grows
    assert f[0] > 0.5


def test_base_fraction_increases_with_mass_ratio():
    base = [predict(25, m, 0.5, 25, n_points=11).attrs["heavy_fraction_base"] for m in (1.01, 1.5, 3, 10, 100)]
    assert np.all(np.diff(base) > 0)


@pytest.mark.parametrize("which", ["low", "high"])
def test_inclination_close_to_the_ends_of_the_flowing_range(which):
    rng = flowing_range()
    theta = rng["theta_min"] + 1e-7 if which == "low" else rng["theta_max"] - 1e-7
    with strict():
        ds = predict(theta, 3.0, 0.5, 25)
    for name in VARIABLES:
        assert np.all(np.isfinite(ds[name].values)), name
    assert ds.attrs["inventory_error"] < 1e-10
    assert np.all(np.diff(ds.heavy_fraction.values) <= 0)
    if which == "high":
        assert ds.attrs["dilute_warning"] != ""


def test_flowing_range_values():
    rng = flowing_range()
    assert math.isclose(rng["theta_min"], math.degrees(math.atan(MU_S / (1 + A * MU_S))), rel_tol=1e-12)
    assert 19.70 < rng["theta_min"] < 19.73
    assert 34.88 < rng["theta_max"] < 34.90
    assert 31.88 < rng["theta_dilute"] < 31.90
    _, inertial, phi = table2_constants(rng["theta_dilute"])
    assert math.isclose(inertial, 1.0, rel_tol=1e-9) and math.isclose(phi, PHI_MIN, rel_tol=1e-9)


def test_dilute_regime_is_flagged():
    assert predict(25, 3, 0.5, 25, n_points=5).attrs["dilute_warning"] == ""
    ds = predict(33, 3, 0.5, 25, n_points=5)
    assert "dilute" in ds.attrs["dilute_warning"] and ds.attrs["regime"].startswith("dilute")
    assert ds.packing_fraction.values[0] < PHI_MIN


def test_callable_c_is_evaluated_at_phi():
    ref = predict(25, 3, 0.5, 25)
    same = predict(25, 3, 0.5, 25, c=lambda phi: 3.0)
    np.testing.assert_array_equal(ref.heavy_fraction.values, same.heavy_fraction.values)
    _, _, phi = table2_constants(25)
    ds = predict(25, 3, 0.5, 25, c=lambda phi: 10.0 - 12.0 * phi)
    assert math.isclose(ds.attrs["c"], 10.0 - 12.0 * phi, rel_tol=1e-12)
    assert "phi" in ds.attrs["c_description"]
    # larger c -> hotter -> less segregation
    assert ds.attrs["heavy_fraction_base"] < ref.attrs["heavy_fraction_base"]


def test_rheology_override_mapping():
    ds = predict(25, 3, 0.5, 25, rheology={"a": 0.0}, n_points=11)
    assert ds.attrs["rheology_a"] == 0.0
    mu = math.tan(math.radians(25))
    assert math.isclose(ds.attrs["friction_coefficient_mu"], mu, rel_tol=1e-14)


# --------------------------------------------------------------------------------------
# bad inputs
# --------------------------------------------------------------------------------------
@pytest.mark.parametrize("theta", [19.0, 19.7, 34.9, 35.0, 36.5, 0.0, -5.0, 90.0, float("nan")])
def test_theta_outside_range_raises_with_range(theta):
    with pytest.raises(ValueError, match=r"19\.71\d* < theta_deg < 34\.88\d*"):
        predict(theta, 3, 0.5, 25)


@pytest.mark.parametrize(
    "kwargs, name",
    [
        (dict(mass_ratio=0.0), "mass_ratio"),
        (dict(mass_ratio=-2.0), "mass_ratio"),
        (dict(mass_ratio=float("inf")), "mass_ratio"),
        (dict(heavy_fraction=-0.1), "heavy_fraction"),
        (dict(heavy_fraction=1.0001), "heavy_fraction"),
        (dict(height=0.0), "height"),
        (dict(height=-3.0), "height"),
        (dict(b=0.0), "b"),
        (dict(b=-0.041), "b"),
        (dict(c=0.0), "c"),
        (dict(c=-3.0), "c"),
        (dict(c=lambda phi: -1.0), "c"),
    ],
)
def test_bad_inputs_name_the_argument(kwargs, name):
    args = dict(theta_deg=25.0, mass_ratio=3.0, heavy_fraction=0.5, height=25.0)
    args.update(kwargs)
    with pytest.raises(ValueError, match=rf"^{name}\b"):
        predict(**args)
    if name != "c" or not callable(kwargs.get("c")):
        with pytest.raises(ValueError, match=rf"^{name}\b"):
            evolve(t_end=10.0, **args)


def test_bad_grid_arguments():
    with pytest.raises(ValueError, match="n_points"):
        predict(25, 3, 0.5, 25, n_points=1)
    with pytest.raises(ValueError, match="y must"):
        predict(25, 3, 0.5, 25, y=[0.0, 30.0])


# --------------------------------------------------------------------------------------
# dataset metadata, NetCDF and command line
# --------------------------------------------------------------------------------------
def test_dataset_metadata_and_netcdf_roundtrip(tmp_path):
    ds = predict(25, 3, 0.5, 25, c=lambda phi: 3.0)
    assert ds.y.values[0] == 0.0 and ds.y.values[-1] == 25.0
    for name in VARIABLES + ["y"]:
        assert ds[name].attrs["units"] and ds[name].attrs["long_name"], name
    for key, value in ds.attrs.items():
        assert type(value) in (str, int, float), (key, type(value))
    for key in ("theta_deg", "mass_ratio", "heavy_fraction_total", "height", "b", "c",
                "rheology_phi_max", "rheology_mu_s", "inventory_error", "dilute_warning",
                "solver_newton_iterations", "log_alpha"):
        assert key in ds.attrs, key
    path = tmp_path / "p.nc"
    ds.to_netcdf(path)
    back = xr.open_dataset(path)
    np.testing.assert_array_equal(back.heavy_fraction.values, ds.heavy_fraction.values)
    back.close()


def test_command_line(tmp_path, capsys):
    out = tmp_path / "prediction.nc"
    rc = cli_main(["--theta", "25", "--mass-ratio", "3", "--heavy-fraction", "0.5",
                   "--height", "25", "--b", "0.041", "--c", "3", "--out", str(out)])
    assert rc == 0 and out.exists()
    with xr.open_dataset(out) as back:
        ref = predict(25, 3, 0.5, 25)
        np.testing.assert_allclose(back.velocity_x.values, ref.velocity_x.values, rtol=1e-15)
    assert cli_main(["--theta", "40", "--mass-ratio", "3", "--heavy-fraction", "0.5",
                     "--height", "25", "--out", str(tmp_path / "x.nc")]) == 2
    assert "theta_deg" in capsys.readouterr().err


def test_module_entry_point(tmp_path, project_root):
    out = tmp_path / "cli.nc"
    env_path = str(project_root / "src")
    proc = subprocess.run(
        [sys.executable, "-m", "analysis.continuum", "--theta", "33", "--mass-ratio", "2",
         "--heavy-fraction", "0.3", "--height", "20", "--n-points", "51", "--out", str(out)],
        capture_output=True, text=True, env={"PYTHONPATH": env_path, "PATH": "/usr/bin:/bin"},
    )
    assert proc.returncode == 0, proc.stderr
    assert "dilute" in proc.stderr
    assert out.exists()


# --------------------------------------------------------------------------------------
# evolve (3.21)
# --------------------------------------------------------------------------------------
def test_evolve_long_time_limit_matches_predict_and_conserves():
    ds = evolve(25, 3.0, 0.5, 25, t_end=2e5, dt=2000.0, n_output=5)
    assert ds.attrs["inventory_error"] < 1e-10
    np.testing.assert_allclose(ds.heavy_inventory.values, 0.5, atol=1e-12)
    f_end = ds.heavy_fraction.values[-1]
    assert np.max(np.abs(f_end - ds.steady_heavy_fraction.values)) < 1e-3
    # and against an independent predict call at the cell centres
    ref = predict(25, 3.0, 0.5, 25, y=ds.y.values).heavy_fraction.values
    assert np.max(np.abs(f_end - ref)) < 1e-4


@pytest.mark.parametrize("dt, t_end", [(1e5, 2e6), (50.0, 1000.0)])
def test_evolve_high_peclet_stable_at_any_dt(dt, t_end):
    with strict():
        ds = evolve(25, 20.0, 0.5, 25, t_end=t_end, dt=dt, n_output=3)
    f = ds.heavy_fraction.values
    assert np.all(np.isfinite(f)) and f.min() >= 0.0 and f.max() <= 1.0
    assert ds.attrs["inventory_error"] < 1e-10
    if t_end > 1e5:
        assert np.max(np.abs(f[-1] - ds.steady_heavy_fraction.values)) < 1e-3


def test_evolve_time_to_95_percent_and_default_case():
    ds = evolve(25, 3.0, 0.5, 25, t_end=12000.0, n_output=61)
    t95 = float(ds.time_to_95_percent)
    assert ds.attrs["t95_reached"] == "yes" and math.isclose(t95, ds.attrs["time_to_95_percent"])
    E = ds.distance_to_steady.values
    t = ds.time.values
    # consistent with the output samples: above 5 % before t95, below after it
    assert np.all(E[t < t95] > 0.05 * E[0])
    assert np.all(E[t > t95] <= 0.05 * E[0])
    assert 1000 < t95 < 12000
    # heavy-on-top start: exact inventory, f in {0, 1} except one cell
    f0 = ds.heavy_fraction.values[0]
    assert abs(f0.mean() - 0.5) < 1e-15 and np.sum((f0 > 0) & (f0 < 1)) <= 1
    # first-order in time: halving dt changes t95 little
    ds2 = evolve(25, 3.0, 0.5, 25, t_end=12000.0, n_output=2, dt=ds.attrs["dt"] / 2)
    assert abs(float(ds2.time_to_95_percent) - t95) < 0.01 * t95


def test_evolve_equal_masses_diffuse_to_uniform():
    ds = evolve(25, 1.0, 0.3, 20, t_end=4e5, dt=5000.0, n_cells=50, n_output=3)
    np.testing.assert_allclose(ds.heavy_fraction.values[-1], 0.3, atol=1e-6)
    assert np.all(ds.steady_heavy_fraction.values == 0.3)


def test_evolve_initial_array_and_validation():
    n = 60
    f0 = np.linspace(0.2, 0.8, n)  # heavy increasing upwards, mean 0.5
    ds = evolve(25, 3.0, 0.5, 25, t_end=100.0, initial=f0, n_output=3)
    assert ds.sizes["y"] == n and ds.attrs["initial"] == "array"
    np.testing.assert_array_equal(ds.heavy_fraction.values[0], f0)
    with pytest.raises(ValueError, match="shape"):
        evolve(25, 3.0, 0.5, 25, t_end=10.0, initial=f0, n_cells=50)
    with pytest.raises(ValueError, match="mean"):
        evolve(25, 3.0, 0.4, 25, t_end=10.0, initial=f0)
    with pytest.raises(ValueError, match=r"\[0, 1\]"):
        evolve(25, 3.0, 0.5, 25, t_end=10.0, initial=f0 * 2 - 0.5)
    with pytest.raises(ValueError, match="initial"):
        evolve(25, 3.0, 0.5, 25, t_end=10.0, initial="sideways")
    with pytest.raises(ValueError, match="t_end"):
        evolve(25, 3.0, 0.5, 25, t_end=0.0)
    with pytest.raises(ValueError, match="dt"):
        evolve(25, 3.0, 0.5, 25, t_end=10.0, dt=-1.0)
    with pytest.raises(ValueError, match="n_cells"):
        evolve(25, 3.0, 0.5, 25, t_end=10.0, n_cells=2)
    with pytest.raises(ValueError, match="19.71"):
        evolve(40, 3.0, 0.5, 25, t_end=10.0)


def test_evolve_dataset_metadata():
    ds = evolve(25, 3.0, 0.5, 25, t_end=50.0, n_output=3, n_cells=40)
    assert ds.heavy_fraction.dims == ("time", "y")
    for name in ("heavy_fraction", "distance_to_steady", "time", "y", "time_to_95_percent"):
        assert ds[name].attrs["units"] and ds[name].attrs["long_name"]
    for key, value in ds.attrs.items():
        assert type(value) in (str, int, float), (key, type(value))
