"""The flow-state guard of the drag fit (issue 33): a tracer case whose own flow ordered while
its runs were recorded keeps only the runs before the onset, with η and φ of those runs.

The synthetic cases obey the granular Stokes law (3.28) while their flow is disordered (the
base flow's shear rate, so η while recorded is the base flow's); after the onset the flow
shears twice as fast (an ordered layer sliding on its planes) and the tracers sink at a
third of the Stokes speed.  Each test can fail: a guard that keeps the ordered runs gives a
c far from the truth, one that drops disordered runs changes a clean case's c."""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr
from test_fits_synthetic import base_flow, tracer_case

from analysis.fields.finished_cases import AnalysisSettings
from analysis.fields.profiles import build_fields
from analysis.fits.drag import drag_fit_dataset
from analysis.fits.tracer_flow import disordered_runs

SETTINGS = AnalysisSettings(bulk_exclusion=3.0)
RUNS = 32
RATE = 0.4


def _base():
    base = base_flow(25.0, 0.56)
    base["shear_rate"] = ("y", np.full(base.sizes["y"], RATE))
    return base


def _case_fields(base, onset, runs=RUNS, record_ordering=True):
    """The tracer case's own fields: blocks (runs) that shear at the base flow's rate before
    ``onset`` and twice as fast from it on (None: never), with their layering amplitude."""
    y = base["y"].values
    edges = np.append(y - 0.5, y[-1] + 0.5)
    rate = np.full(runs, RATE)
    amplitude = np.full(runs, 0.12)
    if onset is not None:
        rate[onset:] = 2 * RATE
        amplitude[onset:] = 0.6
    velocity = rate[:, None] * y[None, :]
    density = np.full((runs, y.size), 1.07)
    stress = np.zeros((runs, 4, y.size))
    blocks = {"number_density": density, "number_density_heavy": 0.0 * density,
              "number_density_light": density, "velocity_x": velocity,
              "velocity_x_heavy": velocity, "velocity_x_light": velocity, "stress_sum": stress}
    ds = build_fields(edges, 36.0, 2.0, blocks, store_blocks=True, attrs={"study": "tracer"})
    ds = ds.assign_coords(block=("block", np.arange(runs)))
    if record_ordering:
        ds["block_layering_amplitude"] = ("block", amplitude)
    return ds


def _tracers(base, mass_ratio, height, onset, rng, runs=RUNS):
    """Stokes-law tracers with the base flow's η; from ``onset`` on they sink at a third."""
    ds = tracer_case(25.0, mass_ratio, height, 3.0, base, rng, runs=runs, noise=0.1)
    if onset is not None:
        late = ds["block"].values >= onset
        middle = 0.5 * (ds["initial_height"].values + ds["final_height"].values)
        v = np.where(late, ds["sinking_velocity"].values / 3.0, ds["sinking_velocity"].values)
        ds["sinking_velocity"] = ("tracer", v)
        ds["initial_height"] = ("tracer", middle + v)
        ds["final_height"] = ("tracer", middle - v)
    return ds


def _fit(onset, rng, record_ordering=True, onsets=None):
    base = _base()
    cases = []
    for i, (m, h) in enumerate((m, h) for m in (2.0, 10.0, 20.0) for h in (8.0, 12.0)):
        k = onset if onsets is None else onsets[i]
        cases.append((_tracers(base, m, h, k, rng), base,
                       _case_fields(base, k, record_ordering=record_ordering)))
    return drag_fit_dataset(cases, SETTINGS)


def test_the_runs_after_the_flow_ordered_are_left_out_and_c_comes_back():
    rng = np.random.default_rng(33)
    guarded = _fit(onset=20, rng=rng)
    c, err = float(guarded["c"].values[0]), float(guarded["c_stderr"].values[0])
    assert abs(c - 3.0) < 4 * err and err < 0.15
    # the onset is the first record of the first five whose median is ordered: two runs
    # early for a step at run 20 (conservative: two disordered runs are dropped too)
    assert np.all(guarded["runs_after_ordering"].values == RUNS - 18)
    assert set(guarded["flow_ordering_status"].values) == {"ordered"}
    assert np.all(guarded["used"].values == 1)
    # η while recorded is the disordered runs' (the base flow's), not the mixed mean
    np.testing.assert_allclose(guarded["viscosity_recorded_over_base"].values, 1.0, rtol=1e-9)
    assert "runs from run 18 on left out" in str(guarded["note"].values[0])

    # the same cases without the ordering record: every run counts and c is far off
    rng = np.random.default_rng(33)
    blind = _fit(onset=20, rng=rng, record_ordering=False)
    c_blind, err_blind = float(blind["c"].values[0]), float(blind["c_stderr"].values[0])
    assert set(blind["flow_ordering_status"].values) == {"not_measured"}
    assert c_blind - 3.0 > 5 * max(err, err_blind)


def test_a_disordered_flow_changes_nothing():
    rng = np.random.default_rng(34)
    guarded = _fit(onset=None, rng=rng)
    rng = np.random.default_rng(34)
    blind = _fit(onset=None, rng=rng, record_ordering=False)
    assert set(guarded["flow_ordering_status"].values) == {"disordered"}
    assert np.all(guarded["runs_after_ordering"].values == 0)
    assert float(guarded["c"].values[0]) == float(blind["c"].values[0])
    assert float(guarded["c_stderr"].values[0]) == float(blind["c_stderr"].values[0])
    assert np.all(np.abs(guarded["flow_velocity_drift"].values) < 1e-9)  # a steady flow


def test_a_case_ordered_from_its_first_run_is_left_out_with_its_reason():
    rng = np.random.default_rng(35)
    onsets = [None, None, 0, None, None, None]  # the m_H 10, y0 8 case
    fit = _fit(onset=None, rng=rng, onsets=onsets)
    used = dict(zip(fit["tracer_case"].values, fit["used"].values))
    assert used["theta25_mH10_y8"] == 0 and sum(used.values()) == 5
    reason = str(fit["reason"].sel(tracer_case="theta25_mH10_y8").values)
    assert "ordered from its first run" in reason and "no tracer recorded" not in reason
    assert "theta25_mH10_y8" in str(fit["note"].values[0])
    c, err = float(fit["c"].values[0]), float(fit["c_stderr"].values[0])
    assert abs(c - 3.0) < 4 * err


def test_the_onset_needs_a_persistent_run_of_ordered_records():
    """One noisy record above the threshold is not an onset (five in a row are)."""
    base = _base()
    rng = np.random.default_rng(36)
    tracers = _tracers(base, 10.0, 8.0, None, rng)
    flow = _case_fields(base, None)
    spiky = flow.copy()
    spiky["block_layering_amplitude"] = spiky["block_layering_amplitude"].copy()
    spiky["block_layering_amplitude"][[5, 17]] = 0.9
    kept, rebuilt = disordered_runs(tracers, spiky)
    assert kept.attrs["flow_ordering_status"] == "disordered"
    assert kept.sizes["tracer"] == tracers.sizes["tracer"] and rebuilt is spiky
    ordered = _case_fields(base, 24)  # ordered and twice as fast from run 24 on
    kept, rebuilt = disordered_runs(tracers, ordered)
    assert kept.attrs["flow_ordering_onset_run"] == 22  # two records before the step (median of five)
    assert kept["block"].values.max() == 21
    # the flow rebuilt from the 22 disordered blocks shears at the base flow's rate
    np.testing.assert_allclose(rebuilt["shear_rate"].sel(y=slice(2, 18)).values, RATE, rtol=1e-9)
    assert not np.allclose(ordered["shear_rate"].sel(y=slice(2, 18)).values, RATE)


def test_fields_that_record_ordering_without_block_means_are_refused():
    base = _base()
    rng = np.random.default_rng(37)
    tracers = _tracers(base, 10.0, 8.0, 10, rng)
    flow = _case_fields(base, 10)
    bare = xr.Dataset({"block_layering_amplitude": flow["block_layering_amplitude"]},
                      coords={"y": flow["y"]})
    with pytest.raises(ValueError, match="no block means"):
        disordered_runs(tracers, bare)
