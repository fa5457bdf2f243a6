"""The rough base: a 1.2 d slice of a random close packing (§2)."""

import numpy as np
import pytest

from analysis.dem.base import generate_base, load_base, save_base


@pytest.fixture(scope="module")
def base():
    return generate_base(6.0, 6.0, seed=3, thickness=1.2, settle_time=25.0)


@pytest.mark.slow
def test_slice_has_the_requested_thickness(base):
    y = base["positions"][:, 1]
    assert y.max() == pytest.approx(0.0)
    assert -1.2 <= y.min() < -1.0  # centres span (almost) the whole 1.2 d slab


@pytest.mark.slow
def test_packing_is_near_random_close_packing(base):
    # frictionless poured spheres jam at phi ~ 0.62-0.64
    assert 0.60 <= base["pile_packing_fraction"] <= 0.66
    # the slice holds about phi * area * thickness / V_p particles (small box: +-20 %)
    assert 0.8 * 0.64 <= base["slab_packing_fraction"] <= 1.2 * 0.64


@pytest.mark.slow
def test_base_covers_the_periodic_box(base):
    x, z = base["positions"][:, 0], base["positions"][:, 2]
    assert x.min() >= 0 and x.max() < 6.0 and z.min() >= 0 and z.max() < 6.0
    # no large holes: every 2d x 2d patch holds base particles
    hist, _, _ = np.histogram2d(x, z, bins=3, range=[[0, 6], [0, 6]])
    assert hist.min() >= 2


@pytest.mark.slow
def test_generation_is_reproducible_and_round_trips(base, tmp_path):
    again = generate_base(6.0, 6.0, seed=3, thickness=1.2, settle_time=25.0)
    np.testing.assert_allclose(again["positions"], base["positions"])
    save_base(base, tmp_path / "b.npz")
    loaded = load_base(tmp_path / "b.npz")
    np.testing.assert_allclose(loaded["positions"], base["positions"])
    assert loaded["seed"] == 3


def test_bad_base_arguments():
    with pytest.raises(ValueError, match="thickness"):
        generate_base(6.0, 6.0, seed=1, thickness=-1.0)
