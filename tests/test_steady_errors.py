"""Errors of a mixture's production means from its correlated equilibration segments
(analysis.fields.steady_errors)."""

import math

import numpy as np
import pytest
import xarray as xr

from analysis.fields.steady_errors import (
    MINIMUM_SEGMENTS,
    relaxation_time,
    window_inefficiency,
    window_mean_error,
    with_correlated_composition_errors,
)


def ar1(rng, a, n):
    """A stationary AR(1) series of unit innovations."""
    x = np.empty(n)
    x[0] = rng.normal() / math.sqrt(1 - a * a)
    noise = rng.normal(size=n)
    for i in range(1, n):
        x[i] = a * x[i - 1] + noise[i]
    return x


@pytest.mark.parametrize("a", [0.0, 0.5, 0.8])
@pytest.mark.parametrize("window", [1, 5, 10, 40])
def test_window_inefficiency_is_the_exact_ar1_sum(a, window):
    """g_w = 1 + 2 Σ_{k<w} (1 − k/w) a^k, the variance of a w-mean over σ²/w, for the AR(1)
    of inefficiency g = (1 + a)/(1 − a); it tends to g for a long window."""
    g = (1 + a) / (1 - a)
    exact = 1 + 2 * sum((1 - k / window) * a**k for k in range(1, window))
    assert window_inefficiency(g, window) == pytest.approx(exact, rel=1e-12)
    assert window_inefficiency(g, 1e6) == pytest.approx(g, rel=1e-4)


@pytest.mark.parametrize("a", [0.5, 0.8])
def test_the_error_covers_the_next_window_s_mean_and_the_blocks_do_not(a):
    """100 segments of a stationary AR(1) series, then a 10-segment 'production': the error
    from the segments covers the production mean (true mean 0) in 68 ± 5 % of 1,000 draws;
    the spread of 5 blocks of the production window, as the fields' block errors are made,
    covers it far less often (correlated blocks look alike)."""
    rng = np.random.default_rng(7)
    covered = covered_by_blocks = 0
    draws = 1000
    for _ in range(draws):
        x = ar1(rng, a, 110)
        equilibration, production = x[:100], x[100:]
        error, g = window_mean_error(equilibration, window=10)
        assert g >= 1
        covered += abs(production.mean()) <= error
        blocks = production.reshape(5, 2).mean(axis=1)
        covered_by_blocks += abs(production.mean()) <= blocks.std(ddof=1) / math.sqrt(5)
    assert 0.63 <= covered / draws <= 0.73
    assert covered_by_blocks / draws < 0.55


def test_too_few_segments_give_no_estimate():
    rng = np.random.default_rng(1)
    assert all(math.isnan(v) for v in window_mean_error(rng.normal(size=MINIMUM_SEGMENTS - 1), 10))
    assert window_mean_error(np.full(80, 0.3), 10) == (0.0, 1.0)


def mixture_fields(rng, n_segments, shift_amplitude=0.03, a=0.8):
    """Fields of a segregated mixture whose equilibration segments fluctuate by a common
    shift of the interface (the slow mode: every bin of the mixing zone moves together)
    plus a little independent noise per bin; production blocks that agree closely."""
    y = np.arange(0.5, 20.0, 1.0)
    profile = 1.0 / (1.0 + np.exp(y - 10.0))
    shift = shift_amplitude * ar1(rng, a, n_segments)
    slope = np.gradient(profile, y)
    segments = profile[None, :] + shift[:, None] * slope[None, :] * 10.0 \
        + 0.002 * rng.normal(size=(n_segments, y.size))
    mean_height = 10.0 + 0.01 * rng.normal(size=n_segments)
    separation = 5.0 - 2.0 * shift
    ds = xr.Dataset({
        "heavy_fraction": ("y", profile), "heavy_fraction_stderr": ("y", np.full(y.size, 1e-3)),
        "equilibration_heavy_fraction": (("segment", "y"), segments),
        "equilibration_mean_height": ("segment", mean_height),
        "equilibration_separation": ("segment", separation),
    }, coords={"y": y})
    ds.attrs.update(equilibration_segment_time=10.0, production_time=100.0, heavy_fraction_total=0.5)
    return ds, segments, slope


def test_a_mixture_s_f_errors_come_from_its_segments():
    """f errors are those of the 10-segment production mean from the segments (not the
    blocks, which are kept); df/dy of a profile whose bins move together has a smaller error
    than neighbouring bins' errors taken as independent give; the heavy centre of mass's
    error is that of its own series ȳ − (1 − f_T) Δy."""
    rng = np.random.default_rng(4)
    ds, segments, slope = mixture_fields(rng, 150)
    out = with_correlated_composition_errors(ds)
    assert np.allclose(out["heavy_fraction_block_stderr"], 1e-3)
    middle = 9  # y = 9.5, in the mixing zone
    expected, _ = window_mean_error(segments[:, middle], 10)
    assert float(out["heavy_fraction_stderr"][middle]) == pytest.approx(expected)
    assert float(out["heavy_fraction_stderr"][middle]) > 5e-3  # the slow mode, not the blocks' 1e-3
    independent = math.hypot(float(out["heavy_fraction_stderr"][middle - 1]),
                             float(out["heavy_fraction_stderr"][middle + 1])) / 2.0
    assert float(out["heavy_fraction_gradient_stderr"][middle]) < 0.8 * independent
    centre_series = ds["equilibration_mean_height"].values - 0.5 * ds["equilibration_separation"].values
    assert out.attrs["heavy_centre_of_mass_stderr"] == pytest.approx(window_mean_error(centre_series, 10)[0])
    assert out["heavy_fraction_inefficiency"][middle] > 2  # a = 0.8: g ≈ 9, estimated from 100
    # the input is untouched
    assert np.allclose(ds["heavy_fraction_stderr"], 1e-3) and "heavy_fraction_block_stderr" not in ds


def test_a_short_run_keeps_its_block_errors():
    ds, _, _ = mixture_fields(np.random.default_rng(2), MINIMUM_SEGMENTS - 1)
    assert with_correlated_composition_errors(ds) is ds
    base = ds.drop_vars("equilibration_heavy_fraction")
    assert with_correlated_composition_errors(base) is base


def test_the_flow_fields_errors_come_from_their_own_segments_too():
    """v_x, γ̇ and φ of a mixture whose segments were recorded (issue 33 point 4): the error of
    each production mean is its own series' (a slow AR(1) surge of the whole velocity profile
    here), not the blocks'; γ̇ from the segments' central differences; φ = n V. A mixture
    recorded before (no such series) keeps its block errors."""
    from analysis.continuum import PARTICLE_VOLUME

    rng = np.random.default_rng(8)
    ds, _, _ = mixture_fields(rng, 150)
    y = ds["y"].values
    n = ds.sizes["segment"]
    surge = 0.05 * ar1(rng, 0.85, n)  # the whole layer speeds up and slows down together
    velocity = (0.3 * y)[None, :] * (1.0 + surge[:, None]) + 0.01 * rng.normal(size=(n, y.size))
    density = 1.07 + 0.005 * rng.normal(size=(n, y.size))
    velocity[:20] = np.nan  # a run resumed from an older checkpoint: recorded from segment 20
    ds = ds.assign(
        velocity_x=("y", 0.3 * y), velocity_x_stderr=("y", np.full(y.size, 1e-3)),
        shear_rate=("y", np.full(y.size, 0.3)), shear_rate_stderr=("y", np.full(y.size, 1e-3)),
        packing_fraction=("y", np.full(y.size, 0.56)), packing_fraction_stderr=("y", np.full(y.size, 1e-4)),
        equilibration_velocity_x=(("segment", "y"), velocity),
        equilibration_number_density=(("segment", "y"), density))
    out = with_correlated_composition_errors(ds)
    top = y.size - 2
    assert float(out["velocity_x_stderr"][top]) == pytest.approx(window_mean_error(velocity[20:, top], 10)[0])
    assert float(out["velocity_x_stderr"][top]) > 10 * 1e-3  # the surge, not the blocks
    rate = np.gradient(velocity[20:], y, axis=1)
    assert float(out["shear_rate_stderr"][5]) == pytest.approx(window_mean_error(rate[:, 5], 10)[0])
    assert float(out["packing_fraction_stderr"][5]) == pytest.approx(
        window_mean_error(density[20:, 5] * PARTICLE_VOLUME, 10)[0])
    assert np.allclose(out["velocity_x_block_stderr"], 1e-3)
    before = with_correlated_composition_errors(ds.drop_vars(["equilibration_velocity_x",
                                                              "equilibration_number_density"]))
    assert np.allclose(before["velocity_x_stderr"], 1e-3) and "velocity_x_block_stderr" not in before


def relaxing(rng, a, n, amplitude, tau):
    """An AR(1) series (stationary s.d. 1/sqrt(1 - a²)) about a level 0 that it approaches
    from ``amplitude`` with the time constant ``tau`` (samples): a run after its spin-up."""
    return ar1(rng, a, n) + amplitude * np.exp(-np.arange(n) / tau)


def test_the_relaxation_time_of_a_summary_series_is_recovered():
    """τ of S + A exp(−t/τ) fitted to a relaxing series (80 samples, τ = 10, an amplitude of
    10 stationary standard deviations): its median within 10 % of the true τ, 90 % of 200 draws
    within 40 % (measured: 5-95 % range 7.5-13.6); a stationary AR(1) series gives NaN in
    ≥ 95 % of 200 draws (its wiggles are no relaxation: the amplitude test; without it 71-75 %
    found one); a constant or too short series gives NaN."""
    rng = np.random.default_rng(11)
    fitted = np.array([relaxation_time(relaxing(rng, 0.5, 80, 12.0, 10.0)) for _ in range(200)])
    assert abs(np.median(fitted) / 10.0 - 1.0) < 0.1
    assert np.mean(np.abs(fitted / 10.0 - 1.0) < 0.4) > 0.9
    for a in (0.5, 0.8):
        stationary = [relaxation_time(ar1(rng, a, 100)) for _ in range(200)]
        assert np.mean(np.isnan(stationary)) >= 0.95
    assert math.isnan(relaxation_time(np.full(80, 2.0))) and math.isnan(relaxation_time(np.ones(5)))


@pytest.mark.parametrize("a", [0.5, 0.8])
def test_a_relaxing_run_s_error_is_that_of_its_fluctuations(a):
    """80 segments that relax by 6 stationary standard deviations with τ = 10 segments (as
    the flow of a bracket after its spin-up), then a 10-segment production at the relaxed
    level 0: about a line and the relaxation (τ fitted to the series) the error covers the
    production mean in 63 % (a = 0.5) and 59 % (a = 0.8) of the draws (measured; it
    understates a little where g ≈ 9 leaves about nine independent samples for four fitted
    parameters); about a line alone the relaxation reads as noise, the error is 1.7-1.9
    times larger and covers in 85-91 %."""
    rng = np.random.default_rng(12)
    amplitude = 6.0 / math.sqrt(1.0 - a * a)
    covered = covered_by_line = 0
    ratios = []
    draws = 300
    for _ in range(draws):
        x = relaxing(rng, a, 90, amplitude, 10.0)
        equilibration, production = x[:80], x[80:]
        error, _ = window_mean_error(equilibration, 10, relaxation=relaxation_time(equilibration))
        line, _ = window_mean_error(equilibration, 10)
        covered += abs(production.mean()) <= error
        covered_by_line += abs(production.mean()) <= line
        ratios.append(line / error)
    assert 0.55 <= covered / draws <= 0.75
    assert covered_by_line / draws > 0.8 and np.nanmedian(ratios) > 1.5


@pytest.mark.parametrize("a", [0.5, 0.8])
def test_a_stationary_run_keeps_its_coverage_with_a_fitted_relaxation(a):
    """A stationary series given the τ its own fit finds (mostly none: NaN, a line): the
    error still covers the next window's mean in 68 ± 6 % of 1,000 draws, as about a line."""
    rng = np.random.default_rng(13)
    covered = 0
    draws = 1000
    for _ in range(draws):
        x = ar1(rng, a, 110)
        equilibration, production = x[:100], x[100:]
        error, _ = window_mean_error(equilibration, 10, relaxation=relaxation_time(equilibration))
        covered += abs(production.mean()) <= error
    assert 0.62 <= covered / draws <= 0.74


def test_the_flow_s_acceleration_after_the_spin_up_is_not_counted_as_noise():
    """A mixture whose flow accelerates after its spin-up (v_x doubles with τ = 10 segments,
    the kinetic energy with it, as the f_T = 0.75 bracket's did) and then fluctuates: its v_x
    errors are those about a line and that relaxation (τ from the kinetic energy), within a
    factor 1.5 of the errors of the same fluctuations without the acceleration, where about
    a line alone they are several times larger; f keeps its line."""
    rng = np.random.default_rng(21)
    ds, _, _ = mixture_fields(rng, 80)
    y = ds["y"].values
    n = ds.sizes["segment"]
    fluctuation = 0.02 * ar1(rng, 0.5, n)[:, None] * (0.3 * y)[None, :] \
        + 0.01 * rng.normal(size=(n, y.size))
    speed_up = 1.0 - 0.5 * np.exp(-np.arange(n) / 10.0)
    steady = (0.3 * y)[None, :] + fluctuation
    accelerating = (0.3 * y)[None, :] * speed_up[:, None] + fluctuation
    density = 1.07 + 0.005 * rng.normal(size=(n, y.size))

    def with_flow(velocity):
        return ds.assign(
            velocity_x=("y", 0.3 * y), velocity_x_stderr=("y", np.full(y.size, 1e-3)),
            shear_rate=("y", np.full(y.size, 0.3)), shear_rate_stderr=("y", np.full(y.size, 1e-3)),
            packing_fraction=("y", np.full(y.size, 0.56)),
            packing_fraction_stderr=("y", np.full(y.size, 1e-4)),
            equilibration_velocity_x=(("segment", "y"), velocity),
            equilibration_number_density=(("segment", "y"), density),
            equilibration_kinetic_energy=("segment", 0.5 * np.mean(velocity**2, axis=1)))

    relaxed = with_correlated_composition_errors(with_flow(accelerating))
    reference = with_correlated_composition_errors(with_flow(steady))
    assert relaxed.attrs["flow_relaxation_segments"] == pytest.approx(10.0, rel=0.4)
    top = slice(y.size // 2, y.size)
    ratio = relaxed["velocity_x_stderr"].values[top] / reference["velocity_x_stderr"].values[top]
    assert 1 / 1.5 < np.median(ratio) < 1.5
    line = np.array([window_mean_error(accelerating[:, j], 10)[0] for j in range(y.size)])[top]
    assert np.median(line / relaxed["velocity_x_stderr"].values[top]) > 3
    assert np.allclose(relaxed["heavy_fraction_stderr"], reference["heavy_fraction_stderr"])


@pytest.mark.parametrize("a", [0.5, 0.8])
def test_the_shortest_series_used_still_covers_and_a_shorter_one_would_not(a):
    """At MINIMUM_SEGMENTS segments the error of a 10-segment window's mean still covers it
    in about 2/3 of the draws (≥ 0.55; 100 segments: 0.63-0.73); at half as many, an AR(1)
    of a = 0.8 is covered far less often: the minimum is needed and is not too low."""
    rng = np.random.default_rng(19)

    def coverage(n):
        covered = estimated = 0
        for _ in range(1000):
            x = ar1(rng, a, n + 10)
            error, _ = window_mean_error(x[:n], window=10, minimum=1)
            if math.isfinite(error):
                estimated += 1
                covered += abs(x[n:].mean()) <= error
        return covered / estimated, estimated

    at_minimum, estimated = coverage(MINIMUM_SEGMENTS)
    assert 0.55 <= at_minimum <= 0.75 and estimated >= 950
    if a == 0.8:
        assert coverage(MINIMUM_SEGMENTS // 2)[0] < 0.47


def test_the_comparison_says_why_a_run_keeps_its_block_flow_errors():
    """A run with too few recorded segments is named as such (not as one without a series),
    one with enough gets the segment errors' words, one recorded before the series the
    blocks' words."""
    from analysis.comparison.steady import DEM_FLOW_ERRORS, dem_flow_errors

    rng = np.random.default_rng(3)
    for n, expected in ((MINIMUM_SEGMENTS - 2, "short"), (MINIMUM_SEGMENTS + 20, "segments")):
        ds, _, _ = mixture_fields(rng, n)
        y = ds["y"].values
        ds = ds.assign(
            velocity_x=("y", 0.3 * y), velocity_x_stderr=("y", np.full(y.size, 1e-3)),
            equilibration_velocity_x=(("segment", "y"),
                                      (0.3 * y)[None, :] + 0.01 * rng.normal(size=(n, y.size))),
            equilibration_number_density=(("segment", "y"), np.full((n, y.size), 1.07)))
        words = dem_flow_errors(with_correlated_composition_errors(ds))
        if expected == "short":
            assert words == DEM_FLOW_ERRORS["short"].format(n=n, minimum=MINIMUM_SEGMENTS)
        else:
            assert words == DEM_FLOW_ERRORS["segments"]
    assert dem_flow_errors(ds.drop_vars(["equilibration_velocity_x", "equilibration_number_density"])) \
        == DEM_FLOW_ERRORS["blocks"]
