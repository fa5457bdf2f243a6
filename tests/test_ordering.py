"""The ordering measure (analysis.fields.ordering): disordered layers below its threshold,
layers ordered into planes above it, and an ordered case never certified nor pooled."""

import itertools
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from analysis.fields.finished_cases import case_table, is_steady, steady_state_status
from analysis.fields.ordering import (
    DISORDERED,
    LAYERING_THRESHOLD,
    NOT_MEASURED,
    ORDERED,
    bond_order,
    layering_amplitude,
    ordering_record,
    ordering_status,
)

DATA = Path(__file__).parent / "data"
#: a 6 d x 6 d box, H = 25 layer: ~760 bulk centres between y = 3 and 22
BULK = (3.0, 22.0)
N_BULK = 760


def planes(rng, spacing=0.85, jitter=0.15):
    """Bulk centres in planes normal to y, each jittered by a Gaussian of ``jitter`` d."""
    heights = np.arange(BULK[0], BULK[1], spacing)
    per_plane = N_BULK // heights.size
    return np.repeat(heights, per_plane) + rng.normal(0.0, jitter, heights.size * per_plane)


@pytest.mark.parametrize("seed", range(20))
def test_disordered_centres_lie_below_the_threshold_and_planes_above(seed):
    rng = np.random.default_rng(seed)
    disordered, _ = layering_amplitude(rng.uniform(*BULK, N_BULK))
    # a jitter of 0.15 d: |<exp(iky)>| = exp(-(2π 0.15/0.85)²/2) ≈ 0.54, weaker than the
    # reference's ordered layer (≈ 0.6 from the modulation of its 1 d bins)
    ordered, _ = layering_amplitude(planes(rng, jitter=0.15))
    assert disordered < LAYERING_THRESHOLD < ordered


def test_the_layering_amplitude_of_jittered_planes_is_the_analytic_one():
    """For planes of spacing a jittered by σ the amplitude is exp(-(2πσ/a)²/2) (to the
    noise of a finite sample, about 1/√N per window)."""
    rng = np.random.default_rng(3)
    for jitter in (0.05, 0.1, 0.15):
        measured, per_window = layering_amplitude(planes(rng, 0.85, jitter))
        expected = np.exp(-0.5 * (2 * np.pi * jitter / 0.85) ** 2)
        assert abs(measured - expected) < 3 / np.sqrt(per_window)


def test_the_measured_disordered_mixture_is_disordered():
    """A snapshot of the project's H = 25 mixture (25°, m_H 3, f_T 0.5) in the 6 d box after
    900 (d/g)^½ from the flowing prediction (benchmarks/ordering_box.py): disordered."""
    snapshot = np.load(DATA / "mixture_L6_H25_disordered.npz")
    record = ordering_record(snapshot["positions"], 6.0, 6.0)
    assert record["layering_amplitude"] < LAYERING_THRESHOLD
    assert record["bond_order"] < 0.25
    assert 700 < record["bulk_particles"] < 800


def fcc(cells=5, layers=8, noise=0.03, seed=0):
    side = np.sqrt(2.0)  # cubic cell of a face-centred cubic packing of unit spheres
    basis = np.array([[0, 0, 0], [0.5, 0.5, 0], [0.5, 0, 0.5], [0, 0.5, 0.5]]) * side
    sites = np.array([np.array(c) * side + b
                      for c in itertools.product(range(cells), range(layers), range(cells))
                      for b in basis])
    return sites + np.random.default_rng(seed).normal(0, noise, sites.shape), cells * side


def test_bond_order_of_a_crystal_and_of_a_random_packing():
    crystal, side = fcc()
    inner = (crystal[:, 1] > 2.0) & (crystal[:, 1] < crystal[:, 1].max() - 2.0)
    assert bond_order(crystal, side, side, inner)["q6_averaged"] > 0.45  # fcc: 0.57
    rng = np.random.default_rng(1)
    gas = np.column_stack([rng.uniform(0, 6, 1000), rng.uniform(0, 20, 1000), rng.uniform(0, 6, 1000)])
    assert bond_order(gas, 6.0, 6.0, (gas[:, 1] > 3) & (gas[:, 1] < 17))["q6_averaged"] < 0.2


def test_status_and_onset():
    """Ordered once the median of 5 consecutive records exceeds the threshold; one noisy
    snapshot above it (the disordered 6 d mixture reached 0.37 once) is not an ordering."""
    series = [0.2, 0.19, 0.37, 0.2, 0.21, 0.2, 0.5, 0.6, 0.55, 0.62, 0.58]
    times = 10.0 * np.arange(1, len(series) + 1)
    assert ordering_status(series, times=times) == (ORDERED, 50.0)
    assert ordering_status(series[:7])[0] == DISORDERED
    assert ordering_status([0.6, 0.62]) == (ORDERED, 0.0)  # fewer records: their median
    assert ordering_status([np.nan])[0] == NOT_MEASURED


def fields(status):
    y = np.arange(0.5, 25.0)
    ds = xr.Dataset({"packing_fraction": ("y", np.full(y.size, 0.57))}, coords={"y": y})
    ds.attrs.update(study="mixture", case="theta25_mH3_fT0.5", steady_state_status="steady",
                    ordering_status=status, ordering_onset_time=1200.0, layering_amplitude_max=0.6)
    return ds


def test_an_ordered_case_is_never_steady_and_the_case_table_says_why():
    ordered, disordered = fields(ORDERED), fields(DISORDERED)
    assert steady_state_status(ordered) == ORDERED and not is_steady(ordered)
    assert is_steady(disordered)
    rows = case_table([ordered, disordered])
    assert [r["used_in_fits"] for r in rows] == [False, True]
    assert rows[0]["ordering_status"] == ORDERED and rows[0]["ordering_onset_time"] == 1200.0
