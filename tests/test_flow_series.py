"""Correlated v_x, γ̇ and φ errors for a mixture published before its flow series were
recorded, from the segment series of a rerun of the same case (issue 33, point 4):
`python -m analysis.campaign flow-series` writes them from the rerun's checkpoints
(analysis.campaign.flow_series) and the comparison takes them where the fields hold none
(analysis.fields.steady_errors.with_flow_errors_from).  No LAMMPS: a stand-in writes the
restart file."""

import dataclasses
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from test_steady_errors import ar1

from analysis.campaign.flow_series import FlowSeriesError, flow_series_dataset
from analysis.dem.case import ChuteCase, Protocol, profile_bin_edges
from analysis.dem.checkpoint import Checkpointer, case_fingerprint
from analysis.fields.steady_errors import (
    MINIMUM_SEGMENTS,
    window_mean_error,
    with_correlated_composition_errors,
    with_flow_errors_from,
)

PROTOCOL = Protocol(spinup_time=1.0, segment_time=10.0, steady_window=6,
                    min_equilibration_time=100.0, max_equilibration_time=3200.0,
                    production_time=100.0, n_blocks=5)


def mixture_case(start="targeted_over", **changes):
    case = ChuteCase(name="theta25_mH3_fT0.5", study="mixture", theta_deg=25.0, height=10.0,
                     length_x=8.0, length_z=8.0, mass_ratio=3.0, heavy_fraction=0.5,
                     protocol=PROTOCOL, seed=2013, initial_arrangement=start, target_ratio=0.95,
                     warm_start_b=0.041, warm_start_c=3.0)
    return dataclasses.replace(case, **changes)


def config_of(case):
    """The configuration chute_case turns into ``case`` (the fields flow_series reads)."""
    return {"name": case.name, "bracket": {"starts": ["targeted_over", "targeted_under"]},
            "case": {"study": "mixture", "theta_deg": case.theta_deg, "mass_ratio": case.mass_ratio,
                     "heavy_fraction": case.heavy_fraction, "friction": case.contact.friction},
            "height": case.height, "box": {"length_x": case.length_x, "length_z": case.length_z},
            "bin_width": case.bin_width, "seed": case.seed, "protocol": dataclasses.asdict(case.protocol),
            "contact": dataclasses.asdict(case.contact)}


class StandInLammps:
    def command(self, text):
        verb, path = text.split()
        assert verb == "write_restart"
        Path(path).write_bytes(b"restart of the stand-in")


def surging_series(rng, n_segments, n_bins, a=0.85):
    """v_x(y) whose whole profile surges together (AR(1)), n(y) with a little noise."""
    y = 0.5 + np.arange(n_bins)
    surge = 0.05 * ar1(rng, a, n_segments)
    velocity = (0.3 * y)[None, :] * (1.0 + surge[:, None]) + 0.01 * rng.normal(size=(n_segments, n_bins))
    density = 1.07 + 0.005 * rng.normal(size=(n_segments, n_bins))
    energy = 50.0 + 5.0 * surge
    return velocity, density, energy


def write_checkpoint(directory, case, velocity, density, energy):
    state = {"phase": "equilibration", "equilibration": {
        "energies": list(energy), "velocity_profiles": velocity.tolist(),
        "density_profiles": density.tolist(), "profiles": [[0.5] * velocity.shape[1]] * len(velocity),
        "separations": [5.0] * len(velocity), "mean_heights": [5.0] * len(velocity)}}
    Checkpointer(directory, case_fingerprint(case), attributes=case.attributes()).save(
        StandInLammps(), state)


def published_fields(case, n_bins, rng):
    """Fields of the case as a mixture run before the series: production means, block errors."""
    y = 0.5 + np.arange(n_bins)
    ds = xr.Dataset({
        "velocity_x": ("y", 0.3 * y), "velocity_x_stderr": ("y", np.full(n_bins, 1e-3)),
        "shear_rate": ("y", np.full(n_bins, 0.3)), "shear_rate_stderr": ("y", np.full(n_bins, 1e-3)),
        "packing_fraction": ("y", np.full(n_bins, 0.56)),
        "packing_fraction_stderr": ("y", np.full(n_bins, 1e-4))}, coords={"y": y})
    ds.attrs.update({k: v for k, v in case.attributes().items() if np.ndim(v) == 0 and v is not None})
    ds.attrs.update(equilibration_segment_time=10.0, production_time=100.0)
    return ds


@pytest.fixture
def rerun(tmp_path):
    """A rerun's two starts checkpointed with 80 / 60 segments of flow series."""
    rng = np.random.default_rng(5)
    case = mixture_case()
    n_bins = len(profile_bin_edges(case)) - 1
    recorded = {}
    for start, n in (("targeted_over", 80), ("targeted_under", 60)):
        series = surging_series(rng, n, n_bins)
        write_checkpoint(tmp_path / start, mixture_case(start), *series)
        recorded[start] = series
    return tmp_path, case, recorded, n_bins


def test_the_series_of_each_start_are_read_from_its_checkpoint(rerun):
    folder, case, recorded, n_bins = rerun
    ds = flow_series_dataset(config_of(case), folder)
    assert list(ds["start"].values) == ["targeted_over", "targeted_under"]
    assert ds["segments_recorded"].values.tolist() == [80, 60]
    np.testing.assert_array_equal(ds["equilibration_velocity_x"].sel(start="targeted_under").values[:60],
                                  recorded["targeted_under"][0])
    assert np.isnan(ds["equilibration_velocity_x"].sel(start="targeted_under").values[60:]).all()
    assert ds.attrs["theta_deg"] == 25.0 and ds.attrs["target_ratio_start"] == 0.95
    assert ds["equilibration_velocity_x"].attrs["units"]  # catalogued (units, long_name)


def test_a_checkpoint_of_another_case_or_without_series_is_refused(rerun, tmp_path):
    folder, case, _, _ = rerun
    with pytest.raises(FlowSeriesError, match="theta_deg 25.0 against 28.0"):
        flow_series_dataset(config_of(mixture_case(theta_deg=28.0)), folder)
    write_checkpoint(folder / "targeted_under", mixture_case("targeted_under"),
                     np.empty((0, 0)), np.empty((0, 0)), [])
    with pytest.raises(FlowSeriesError, match="holds no flow series"):
        flow_series_dataset(config_of(case), folder)
    with pytest.raises(FlowSeriesError, match="no committed checkpoint"):
        flow_series_dataset(config_of(case), tmp_path / "nowhere")


def test_published_fields_take_the_pooled_error_of_the_rerun_s_starts(rerun):
    """Each start's error is what the fields would get with that start's series as their
    own (the same AR(1) window error); the fields get the root of the mean variance."""
    folder, case, _, n_bins = rerun
    series = flow_series_dataset(config_of(case), folder)
    fields = published_fields(case, 12, np.random.default_rng(1))  # trimmed: 12 of the 16 bins
    out = with_flow_errors_from(fields, series)
    own = []
    for start in series["start"].values:
        one = series.sel(start=start).isel(y=slice(0, 12))
        recorded = np.isfinite(one["equilibration_velocity_x"].values).any(axis=1)
        as_own = fields.assign(
            equilibration_velocity_x=(("segment", "y"), one["equilibration_velocity_x"].values[recorded]),
            equilibration_number_density=(("segment", "y"), one["equilibration_number_density"].values[recorded]),
            equilibration_kinetic_energy=("segment", one["equilibration_kinetic_energy"].values[recorded]),
            equilibration_heavy_fraction=(("segment", "y"), np.full((recorded.sum(), 12), 0.5)),
            heavy_fraction=("y", np.full(12, 0.5)), heavy_fraction_stderr=("y", np.full(12, 1e-3)))
        own.append(with_correlated_composition_errors(as_own, minimum=MINIMUM_SEGMENTS))
    for name in ("velocity_x", "shear_rate", "packing_fraction"):
        expected = np.sqrt(np.mean([o[f"{name}_stderr"].values ** 2 for o in own], axis=0))
        np.testing.assert_allclose(out[f"{name}_stderr"].values, expected, rtol=1e-12)
        np.testing.assert_array_equal(out[f"{name}_block_stderr"].values, fields[f"{name}_stderr"].values)
    top = 10  # the surge dominates high up: far above the blocks' 1e-3
    assert out["velocity_x_stderr"].values[top] > 10 * 1e-3
    assert "borrowed" in out.attrs["flow_error_note"] and out.attrs["flow_errors_borrowed_from"]


def test_the_borrowed_error_covers_the_other_run_s_production_mean():
    """Two independent runs of one stationary AR(1) process: the error measured on the
    rerun's 80 segments covers the first run's 10-segment production mean (true mean 0) as
    often as the first run's own error would (about 2/3 of the draws)."""
    rng = np.random.default_rng(23)
    covered = own_covered = 0
    for _ in range(600):
        first, rerun_series = ar1(rng, 0.8, 110), ar1(rng, 0.8, 80)
        borrowed, _ = window_mean_error(rerun_series, 10)
        own, _ = window_mean_error(first[:100], 10)
        covered += abs(first[100:].mean()) <= borrowed
        own_covered += abs(first[100:].mean()) <= own
    assert 0.58 <= covered / 600 <= 0.76
    assert abs(covered - own_covered) / 600 < 0.08


def test_fields_with_their_own_series_or_of_another_case_are_not_given_borrowed_errors(rerun):
    folder, case, _, _ = rerun
    series = flow_series_dataset(config_of(case), folder)
    fields = published_fields(case, 12, np.random.default_rng(1))
    own = fields.assign_attrs(flow_error_note="their own")
    assert with_flow_errors_from(own, series) is own
    with pytest.raises(ValueError, match="mass_ratio 3.0 against 2.0"):
        with_flow_errors_from(fields.assign_attrs(mass_ratio=2.0), series)
    with pytest.raises(ValueError, match="bins"):
        with_flow_errors_from(published_fields(case, series.sizes["y"] + 1, np.random.default_rng(1)),
                              series)


def test_the_scene_s_flow_series_folder_must_exist():
    import copy

    from conftest import PROJECT

    from analysis.campaign.config import load_config, validate_scene

    scene = load_config(PROJECT / "config.yaml")["scenes"]["reference_mixtures"]
    assert not [p for p in validate_scene("reference_mixtures", scene) if "flow_series_from" in p]
    wrong = copy.deepcopy(scene)
    wrong["flow_series_from"] = "reference_mixtures/no_such_folder"
    (problem,) = [p for p in validate_scene("reference_mixtures", wrong) if "flow_series_from" in p]
    assert "is not a folder" in problem
