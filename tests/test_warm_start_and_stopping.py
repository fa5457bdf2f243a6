"""Warm start from the continuum prediction and convergence-aware stopping of production."""

import numpy as np
import pytest

from analysis.continuum import predict
from analysis.dem import extract
from analysis.dem.base import generate_base
from analysis.dem.case import ChuteCase, Protocol
from analysis.dem.chute import ChuteSimulation, simulate

#: every test here starts LAMMPS (directly or through a Snakemake run)
pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def base_positions():
    return generate_base(6.0, 6.0, seed=8, settle_time=15.0)["positions"]


def test_predicted_start_places_heavy_particles_as_the_model_does(base_positions):
    case = ChuteCase(name="warm", study="mixture", theta_deg=25.0, height=10.0, length_x=6.0,
                     length_z=6.0, mass_ratio=3.0, heavy_fraction=0.5,
                     initial_arrangement="predicted", seed=4, warm_start_b=0.041,
                     warm_start_c=3.0)
    sim = ChuteSimulation(case, base_positions=base_positions)
    try:
        x = extract.gather(sim.lmp, "x", count=3)
        types = extract.gather(sim.lmp, "type", integer=True)
    finally:
        sim.close()
    flow = types != 3
    heavy = types[flow] == 2
    assert heavy.sum() == sim.n_heavy == round(0.5 * sim.n_flow)
    # by rank in height, the heavy fraction follows the prediction f(y/H)
    order = np.argsort(x[flow, 1])
    quarters = np.array_split(heavy[order], 4)
    measured = np.array([q.mean() for q in quarters])
    prediction = predict(25.0, 3.0, 0.5, 10.0, b=0.041, c=3.0)
    y = prediction["y"].values
    f = prediction["heavy_fraction"].values
    expected = np.array([f[(y >= 2.5 * k) & (y < 2.5 * (k + 1))].mean() for k in range(4)])
    np.testing.assert_allclose(measured, expected, atol=0.15)
    assert measured[0] > 0.8 and measured[-1] < 0.2  # heavy below, light above


def small_base_case(target_error, max_blocks):
    protocol = Protocol(spinup_time=1.0, segment_time=0.5, steady_window=4,
                        min_equilibration_time=0.0, max_equilibration_time=2.0,
                        production_time=1.0, n_blocks=2, sample_interval=0.1,
                        msd_max_lag=0.3, msd_fit_start=0.1, msd_origin_interval=0.2,
                        target_error=target_error, max_blocks=max_blocks)
    return ChuteCase(name="stop", study="base", theta_deg=25.0, height=5.0, length_x=6.0,
                     length_z=6.0, protocol=protocol, seed=2)


@pytest.mark.parametrize("target, stopped_by, blocks", [(10.0, "target_error", 2),
                                                        (1e-9, "max_blocks", 4)])
def test_production_stops_at_the_target_error_or_the_longest_run(base_positions, target,
                                                                 stopped_by, blocks):
    ds = simulate(small_base_case(target, 4), base_positions)
    assert ds.attrs["production_stopped_by"] == stopped_by
    assert ds.sizes["block"] == blocks
    assert ds.attrs["production_time"] == pytest.approx(blocks * ds.attrs["block_duration"])
    assert np.isfinite(ds.attrs["production_error"])
    if stopped_by == "target_error":
        assert ds.attrs["production_error"] <= target


def test_equilibration_history_of_f_is_recorded_and_starts_heavy_on_top(base_positions):
    """The fields file keeps f(y) of every equilibration segment (the approach to steady
    state the warm-start benchmark measures); from a heavy-on-top start the first segment
    still has the heavy particles in the upper half of the layer."""
    protocol = Protocol(spinup_time=0.5, segment_time=0.5, steady_window=4,
                        min_equilibration_time=2.0, max_equilibration_time=2.0,
                        production_time=1.0, n_blocks=2, sample_interval=0.1,
                        msd_max_lag=0.3, msd_fit_start=0.1, msd_origin_interval=0.2)
    case = ChuteCase(name="history", study="mixture", theta_deg=25.0, height=8.0, length_x=6.0,
                     length_z=6.0, mass_ratio=3.0, heavy_fraction=0.5, protocol=protocol,
                     seed=5, initial_arrangement="heavy_on_top")
    ds = simulate(case, base_positions)
    history = ds["equilibration_heavy_fraction"]
    assert history.dims == ("segment", "y")
    assert history.sizes["segment"] == ds.sizes["segment"] == 4
    assert history.attrs["units"] == "1" and "equilibration" in history.attrs["long_name"]
    first = history.values[0]
    occupied = np.flatnonzero(ds["packing_fraction"].values > 0.05)  # still dilated here
    lower, upper = np.array_split(occupied, 2)
    assert np.nanmean(first[upper]) > 0.75 and np.nanmean(first[lower]) < 0.25
    separation = ds["equilibration_separation"]
    assert separation.attrs["units"] == "1" and separation.attrs["reduced_units"] == "d"
    assert separation.sizes["segment"] == 4
    assert separation.values[0] < -1.0  # heavy on top: light centre of mass lower
    assert ds.attrs["steady_state_separation_change"] == pytest.approx(
        separation.values[2:].mean() - separation.values[:2].mean())
    assert np.all((history.values[np.isfinite(history.values)] >= 0)
                  & (history.values[np.isfinite(history.values)] <= 1))
