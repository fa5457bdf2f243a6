"""Targeted bracket starts, the powered straddle test and the stopping rule's coverage
(issue 34): analysis.dem.targeted, analysis.fields.steady_state.straddle,
analysis.dem.synthetic_bracket."""

import copy
import dataclasses
from pathlib import Path

import numpy as np
import pytest

from analysis.dem.synthetic_bracket import (
    SyntheticBracket,
    certified_interval,
    coverage,
    histories,
    run_rule,
)
from analysis.fields import steady_state

PROJECT = Path(__file__).resolve().parents[1]
MIXTURES = PROJECT / "reference_mixtures" / "mixture"
PROTOCOL = {"min_equilibration_time": 100.0, "segment_time": 10.0, "steady_window": 6}
POWER = {"precision": 0.02, "separation_precision": 0.05, "rule": "power"}


# ------------------------------------------------------------------ targeted starts
def _logistic_prediction(height=26.0, width=2.0):
    import xarray as xr

    y = np.linspace(0.0, height, 1001)
    f = 1.0 / (1.0 + np.exp((y - height / 2) / width))
    return xr.Dataset({"heavy_fraction": ("y", f), "packing_fraction": ("y", np.full_like(y, 0.56))},
                      coords={"y": y})


@pytest.mark.parametrize("target", [0.80, 0.88, 0.93])
def test_a_targeted_assignment_hits_its_scaled_separation_to_one_swap(target):
    """Exactly n_H heavy particles whose (ȳ_L − ȳ_H)/ȳ at the actual heights is the target
    to within one particle's swap (≈ layer height / n_H / ȳ)."""
    from analysis.dem.targeted import scaled_separation, targeted_heavy

    rng = np.random.default_rng(3)
    heights = np.sort(rng.uniform(0.5, 26.0, 1800))
    is_heavy, ratio, _ = targeted_heavy(heights, 900, _logistic_prediction(), target, rng)
    assert is_heavy.sum() == 900
    assert ratio == pytest.approx(scaled_separation(heights, is_heavy))
    one_swap = 26.0 / 900 / heights.mean()
    assert abs(ratio - target) <= one_swap
    # the heavy ones lie below: the mean heavy height is below the light one
    assert heights[is_heavy].mean() < heights[~is_heavy].mean()


def test_a_target_beyond_what_the_profile_reaches_takes_the_extreme_arrangement():
    """A dense, nearly fully segregated flow puts the upper target above what the drawn
    profile reaches (θ = 24°: 0.9794 against at most 0.9780): the start is then the most
    segregated arrangement, the heavy particles lowest, which lies above every steady state
    with a mixed zone; a target below the reach takes the heavy particles highest."""
    from analysis.dem.targeted import scaled_separation, targeted_heavy

    rng = np.random.default_rng(4)
    heights = rng.uniform(0.5, 26.0, 1000)
    lowest = heights <= np.sort(heights)[499]
    is_heavy, ratio, _ = targeted_heavy(heights, 500, _logistic_prediction(), 1.2, rng)
    assert np.array_equal(is_heavy, lowest)
    assert ratio == pytest.approx(scaled_separation(heights, lowest))
    _, reachable, _ = targeted_heavy(heights, 500, _logistic_prediction(), 0.5, rng)
    assert ratio > reachable
    is_heavy, ratio, _ = targeted_heavy(heights, 500, _logistic_prediction(), -2.0, rng)
    assert np.array_equal(is_heavy, ~lowest) and ratio < 0


def test_the_profile_separation_of_complete_segregation_is_one():
    """f = 1 below the middle of a uniform layer, 0 above: ȳ_L = 3H/4, ȳ_H = H/4, ȳ = H/2,
    so Δy/ȳ = 1 (the analytic limit)."""
    from analysis.dem.targeted import profile_scaled_separation

    y = np.linspace(0, 20, 200001)
    f = (y < 10).astype(float)
    assert profile_scaled_separation(y, f, np.ones_like(y)) == pytest.approx(1.0, abs=1e-4)


def test_an_uncertified_mixture_cannot_correct_the_estimate(tmp_path):
    """A mixture that ended steady_one_sided (as the first m_H 2 run did) measures no miss;
    the same file certified does."""
    import xarray as xr

    from analysis.dem.targeted import TargetError, read_neighbour

    certified = MIXTURES / "theta25_mH2_fT0.5" / "fields.nc"
    assert read_neighbour(certified, 0.041, 3.0, None, 0.58).measured_ratio > 0
    with xr.open_dataset(certified) as ds:
        uncertified = ds.load().assign_attrs(steady_state_status="steady_one_sided")
    uncertified.to_netcdf(tmp_path / "fields.nc")
    with pytest.raises(TargetError, match="not a certified bracketed mixture"):
        read_neighbour(tmp_path / "fields.nc", 0.041, 3.0, None, 0.58)


def test_the_estimate_of_the_canonical_mixture_from_its_neighbours():
    """The calibrated predictor with c(φ) misses the two other certified m_H 3 mixtures by
    under 1 % in Δy/ȳ (28° 0.03 %; f_T 0.25 0.56 % since its rerun of 2026-12-25, 0.07 %
    before), and its corrected estimate for the canonical one lies within 1 % of that
    mixture's own certified value (which the estimate does not use)."""
    from analysis.campaign.config import drag_law
    from analysis.core.contact import ContactModel
    from analysis.dem.case import ChuteCase, Protocol
    from analysis.dem.targeted import case_model, estimate, read_neighbour

    case = ChuteCase(name="c", study="mixture", theta_deg=25.0, height=25.0, length_x=8.0,
                     length_z=8.0, mass_ratio=3.0, heavy_fraction=0.5,
                     contact=ContactModel(), protocol=Protocol(),
                     initial_arrangement="targeted_over", warm_start_b=0.041, warm_start_c=3.0,
                     warm_start_rheology=str(PROJECT / "reference/fits/rheology.json"),
                     warm_start_c_of_phi=drag_law(PROJECT / "reference/fits/coefficients.json"))
    neighbours = [MIXTURES / "theta28_mH3_fT0.5" / "fields.nc",
                  MIXTURES / "theta25_mH3_fT0.25" / "fields.nc"]
    result = estimate(case, neighbours)
    assert all(abs(n.miss - 1) < 0.01 for n in result.neighbours)
    _, c, rheology = case_model(case)
    own = read_neighbour(MIXTURES / "theta25_mH3_fT0.5" / "fields.nc", 0.041, c, rheology, 0.58)
    assert result.ratio == pytest.approx(own.measured_ratio, rel=0.01)
    assert result.target("targeted_over", 0.01) > result.ratio > result.target("targeted_under", 0.01)


# ------------------------------------------------------------------ the straddle test
def test_a_pair_whose_starts_lie_on_the_same_side_is_not_certified():
    """Both starts above the steady state (offsets +0.4 and +0.1 d): they may converge,
    but the powered test finds no start below and the case says so."""
    model = SyntheticBracket(offsets=(0.4, 0.1), relaxation_times=(300.0, 300.0))
    rng = np.random.default_rng(11)
    outcomes = [run_rule(model, PROTOCOL, POWER, 120, rng) for _ in range(3)]
    assert all(o.status != steady_state.STEADY for o in outcomes)
    assert all(o.missing_start == "below" for o in outcomes)


def test_the_one_segment_sign_test_certifies_the_same_side_pair_the_powered_one_refuses():
    """The old rule's sign test is noise for a start at the steady state: with one start
    above and one at it, the sign rule certifies most such pairs; the power rule, tested
    after every segment, rarely (its rate under repeated testing is measured by
    benchmarks/bracket_coverage.py)."""
    model = SyntheticBracket(offsets=(0.3, 0.0), relaxation_times=(200.0, 200.0))
    rng = np.random.default_rng(12)
    sign = [run_rule(model, PROTOCOL, {**POWER, "rule": "sign"}, 100, rng) for _ in range(30)]
    power = [run_rule(model, PROTOCOL, POWER, 100, rng) for _ in range(30)]
    # benchmarks/bracket_coverage.py ("same side", 150 brackets): 97 % against 8.7 %
    assert np.mean([o.status == steady_state.STEADY for o in sign]) >= 0.8
    assert np.mean([o.status == steady_state.STEADY for o in power]) <= 0.25
    assert all(o.missing_start == "below" for o in power if o.status != steady_state.STEADY)


def test_straddle_offsets_and_errors_on_a_noiseless_pair():
    """Two noiseless exponential approaches from ±0.2: the early offsets are the early means
    minus each start's own final mean, with signs opposite."""
    t = 10.0 * np.arange(1, 61)
    a, b = 1.0 + 0.2 * np.exp(-t / 100), 1.0 - 0.2 * np.exp(-t / 100)
    result = steady_state.straddle(a, b, window=10, segments=10, inefficiency=float("nan"))
    assert result["bracketed"] and result["missing_start"] == "none"
    assert result["start_offset"][0] == pytest.approx(np.mean(a[:10]) - np.mean(a[-10:]))
    assert result["start_offset"][0] > 0 > result["start_offset"][1]


# ------------------------------------------------------------------ coverage (small)
def test_the_power_rule_covers_the_steady_state_on_synthetic_brackets():
    """A small version of benchmarks/bracket_coverage.py: 12 brackets like the canonical
    mixture's targeted starts; every certified one holds Δy* in its interval (the benchmark
    measures the rate, ≥ 95 %), and most certify within the run."""
    model = SyntheticBracket()
    rng = np.random.default_rng(2026)
    outcomes = [run_rule(model, PROTOCOL, POWER, 150, rng) for _ in range(12)]
    summary = coverage(outcomes)
    assert summary["certified"] >= 10
    assert summary["interval_coverage"] >= 0.9
    for o in outcomes:
        if o.status == steady_state.STEADY:
            assert o.interval[0] < o.interval[1]


def test_synthetic_histories_relax_to_the_known_steady_state():
    model = dataclasses.replace(SyntheticBracket(), separation_noise=0.0, profile_noise=0.0)
    starts = histories(model, 400, np.random.default_rng(0))
    for s, offset in zip(starts, model.offsets):
        assert s["separations"][0] - model.steady_separation == pytest.approx(
            offset * np.exp(-10.0 / 750.0), rel=0.5)
        assert s["separations"][-1] == pytest.approx(model.steady_separation, abs=0.02)
    profile = model.profile(np.array([model.steady_separation]))[0]
    assert np.all(np.diff(profile) < 0)  # heavy below


def test_certified_interval_spans_both_windows():
    assert certified_interval((12.5, 12.4), (0.02, 0.01)) == pytest.approx((12.38, 12.54))


# ------------------------------------------------------------------ replay
def test_the_sign_rule_replayed_reproduces_the_recorded_verdict():
    """The 28° mixture certified at t = 1650 (d/g)^½ under the rule it ran with."""
    import sys

    sys.path.insert(0, str(PROJECT / "benchmarks"))
    from bracket_replay import replay_case

    rows = {r["rule"]: r for r in replay_case(str(MIXTURES / "theta28_mH3_fT0.5" / "fields.nc"),
                                              rules=("sign",))}
    assert rows["sign"]["status"] == steady_state.STEADY
    assert rows["sign"]["time"] == pytest.approx(rows["sign"]["recorded_time"], abs=10.0)


# ------------------------------------------------------------------ configuration
def test_targeted_starts_need_their_partner_and_existing_neighbours():
    from analysis.campaign.config import load_config, validate_scene

    scene = copy.deepcopy(load_config(PROJECT / "config.yaml")["scenes"]["bracket_validation"])
    assert validate_scene("v", scene) == []
    lonely = copy.deepcopy(scene)
    lonely["studies"]["mixture"]["bracket"]["starts"] = ["targeted_over", "heavy_on_bottom_flowing"]
    assert any("needs its partner" in p for p in validate_scene("v", lonely))
    missing = copy.deepcopy(scene)
    missing["studies"]["mixture"]["bracket"]["target_from"] = ["reference_mixtures/nothing.nc"]
    assert any("does not exist" in p for p in validate_scene("v", missing))


def test_a_targeted_case_configuration_names_its_model_files():
    from analysis.campaign.config import CaseSpec, case_config, load_config

    scene = load_config(PROJECT / "config.yaml")["scenes"]["bracket_validation"]
    config = case_config(scene, CaseSpec("mixture", 25.0, 0.5, 3.0, 0.5))
    assert config["continuum"]["rheology"] == "reference/fits/rheology.json"
    # the c(φ) of the tracer fit as numbers: a refit reruns the case
    from analysis.fits.coefficients import read_coefficients
    fit = read_coefficients(PROJECT / "reference/fits/coefficients.json")["c_of_phi"]
    assert config["continuum"]["c_of_phi"]["slope"] == pytest.approx(fit["slope"])
    assert config["bracket"]["rule"] == "power"
    # the published mixtures keep the configuration they ran with (adopt_from): those run
    # before issue 34 none of the new keys and the old starts, those after the new protocol
    import json
    published = json.loads((PROJECT / "reference_mixtures" / "cases.json").read_text())
    kinds = set()
    for recorded in published["mixture"].values():
        if recorded["bracket"]["starts"] == ["heavy_on_bottom_flowing", "predicted_above"]:
            assert not {"rule", "target_from", "target_offset"} & set(recorded["bracket"])
            assert "rheology" not in recorded["continuum"]
            kinds.add("old")
        else:
            assert recorded["bracket"]["starts"] == ["targeted_over", "targeted_under"]
            assert recorded["bracket"]["rule"] == "power" and recorded["bracket"]["target_from"]
            assert recorded["continuum"]["rheology"] == "reference/fits/rheology.json"
            kinds.add("targeted")
    assert "old" in kinds
