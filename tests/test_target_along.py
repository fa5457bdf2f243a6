"""The predictor's miss along a sweep (``bracket.target_along``): the neighbours' misses fitted
by a line in the sweep variable instead of averaged (analysis.dem.targeted.combined_miss)."""

import copy

import numpy as np
import pytest
from conftest import PROJECT

from analysis.campaign.config import case_configs, load_config, target_along_problems
from analysis.dem.targeted import Neighbour, TargetError, combined_miss

SCENE = "reference_mixtures"


def neighbour(mass_ratio, miss, theta=25.0, heavy_fraction=0.5):
    """A certified mixture whose measured Δy/ȳ is ``miss`` times its prediction (0.95)."""
    return Neighbour(f"m{mass_ratio}/fields.nc", theta, mass_ratio, heavy_fraction,
                     0.95 * miss, 0.95)


def test_without_a_sweep_variable_the_miss_is_the_mean():
    found = [neighbour(3.0, 0.999), neighbour(3.0, 1.001), neighbour(2.0, 1.036)]
    miss, spread = combined_miss(found)
    assert miss == pytest.approx(np.mean([0.999, 1.001, 1.036]))
    assert spread == pytest.approx(np.std([0.999, 1.001, 1.036], ddof=1))
    assert combined_miss([]) == (1.0, pytest.approx(np.nan, nan_ok=True))


def test_the_line_along_the_mass_ratio_extrapolates_to_the_next_point():
    """Misses 0.999, 1.001, 0.997 at m_H 3 and 1.036 at m_H 2: the line at m_H 1.5 is
    numpy's least-squares line there (about 1.055), beyond the mean (1.008) by 4.6 % — more
    than a bracket's 2 % offset, the reason both default starts could lie below."""
    found = [neighbour(3.0, 0.999), neighbour(3.0, 1.001), neighbour(3.0, 0.997),
             neighbour(2.0, 1.036)]
    miss, spread = combined_miss(found, "mass_ratio", 1.5)
    slope, intercept = np.polyfit([3.0, 3.0, 3.0, 2.0], [0.999, 1.001, 0.997, 1.036], 1)
    assert miss == pytest.approx(intercept + slope * 1.5)
    assert 1.05 < miss < 1.06 and 0 < spread < 0.02
    # at a value of the neighbours the line passes through their mean there
    assert combined_miss(found, "mass_ratio", 2.0)[0] == pytest.approx(1.036)


def test_the_line_s_error_covers_the_true_miss():
    """Eight neighbours along m_H 2–3 whose misses lie on a known line with noise 0.005: the
    stated standard error of the line at m_H 1.5 (an extrapolation) covers the true miss
    there in 60-76 % of 400 draws (measured 64.6 % of 4,000: Student's t with six residual
    degrees of freedom gives 64 % at one standard error)."""
    rng = np.random.default_rng(5)
    x = np.array([2.0, 2.0, 2.5, 2.5, 3.0, 3.0, 3.0, 3.0])
    truth = lambda m: 1.1 - 0.033 * m  # noqa: E731
    covered = 0
    for _ in range(400):
        found = [neighbour(m, truth(m) + 0.005 * rng.normal()) for m in x]
        miss, spread = combined_miss(found, "mass_ratio", 1.5)
        covered += abs(miss - truth(1.5)) <= spread
    assert 0.60 <= covered / 400 <= 0.76


def test_one_value_of_the_variable_is_refused():
    with pytest.raises(TargetError, match="one value"):
        combined_miss([neighbour(3.0, 0.999), neighbour(3.0, 1.001)], "mass_ratio", 1.5)
    with pytest.raises(TargetError, match="not one of"):
        combined_miss([neighbour(3.0, 0.999)], "seed", 1.5)


@pytest.fixture(scope="module")
def scene():
    return copy.deepcopy(load_config(PROJECT / "config.yaml")["scenes"][SCENE])


def test_the_scene_refuses_a_line_its_neighbours_cannot_draw(scene):
    """The committed m_H 3 neighbours alone: along m_H they give no line (a clear error
    before any run), along θ they do; with the certified m_H 2 (the scene as committed)
    they give one along m_H; an unknown variable is named."""
    committed = copy.deepcopy(scene["studies"]["mixture"]["bracket"])
    assert committed["target_along"] == "mass_ratio"
    assert any("mH2_" in path for path in committed["target_from"])
    assert target_along_problems("s", committed) == []
    bracket = copy.deepcopy(committed)
    bracket["target_from"] = [p for p in committed["target_from"] if "mH3_" in p]
    bracket["target_along"] = None
    assert target_along_problems("s", bracket) == []  # unset
    bracket["target_along"] = "mass_ratio"
    (problem,) = target_along_problems("s", bracket)
    assert "target_along: mass_ratio" in problem and "1 distinct value(s) [3.0]" in problem
    bracket["target_along"] = "theta_deg"
    assert target_along_problems("s", bracket) == []
    bracket["target_along"] = "seed"
    assert "not one of" in target_along_problems("s", bracket)[0]


def test_unset_it_leaves_every_case_configuration_as_it_was(scene):
    """A running pack's fingerprint rests on its case configuration: the option unset (None,
    as the schema's default fills it) adds nothing to any case — the same configurations as
    a scene that never had the key."""
    without = copy.deepcopy(scene)
    without["studies"]["mixture"]["bracket"].pop("target_along", None)
    unset = copy.deepcopy(without)
    unset["studies"]["mixture"]["bracket"]["target_along"] = None
    before, after = case_configs(without)["mixture"], case_configs(unset)["mixture"]
    assert after == before
    assert all("target_along" not in c["bracket"] for c in after.values())
    along = copy.deepcopy(scene)
    along["studies"]["mixture"]["bracket"]["target_along"] = "theta_deg"
    assert all(c["bracket"]["target_along"] == "theta_deg"
               for c in case_configs(along)["mixture"].values())
