"""The price of the paper's figure set (issue 35, point 4): the expected time to a bracket's
verdict from the certified mixtures of its protocol, scaled by the bulk shear rate."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from analysis.campaign import bracket_cost
from analysis.campaign.config import load_config
from analysis.campaign.cost_estimate import figure_set_estimate, format_figure_set

PROJECT = Path(__file__).resolve().parents[1]
CALIBRATION = {"host": "test", "measured": "now", "seconds_per_step": 1e-5,
               "seconds_per_atom_step": 1e-7, "job_startup_seconds": 1.0,
               "analysis_job_seconds": 1.0, "pile_seconds_per_atom_step": 1e-7,
               "runs": [{"atoms": 100, "steps": 1000, "seconds": 0.02},
                        {"atoms": 1000, "steps": 1000, "seconds": 0.11}]}
POWER = ("targeted_over, targeted_under", "power")


def _mixture(folder: Path, case: str, theta: float, time: float, status="steady",
             starts=POWER[0], rule="power", mass_ratio=None, cap=3200.0) -> None:
    path = folder / "mixture" / case / "fields.nc"
    path.parent.mkdir(parents=True)
    attrs = {"certification": "bracket", "steady_state_status": status,
             "bracket_starts": starts, "bracket_rule": rule, "theta_deg": theta,
             "equilibration_time": time, "protocol_max_equilibration_time": cap,
             "protocol_segment_time": 10.0}
    if mass_ratio is not None:
        attrs["mass_ratio"] = mass_ratio
    xr.Dataset(attrs=attrs).to_netcdf(path)


def _config(theta: float, mass_ratio=None) -> dict:
    case = {"theta_deg": theta} if mass_ratio is None else {"theta_deg": theta, "mass_ratio": mass_ratio}
    return {"certification": "bracket", "case": case,
            "bracket": {"starts": ["targeted_over", "targeted_under"], "rule": "power"}}


def test_the_expectation_is_the_certified_strain_over_the_shear_rate(tmp_path):
    rates = {22.0: 0.1, 25.0: 0.4, 28.0: 0.8}
    _mixture(tmp_path, "a", 25.0, 800.0)            # strain 320
    _mixture(tmp_path, "b", 28.0, 500.0)            # strain 400
    _mixture(tmp_path, "c", 26.5, 600.0)            # γ̇ 0.6 (linear): strain 360
    # not comparable: another protocol, not certified, θ outside the base flows
    _mixture(tmp_path, "d", 25.0, 10.0, starts="heavy_on_bottom_flowing, predicted_above",
             rule="sign")
    _mixture(tmp_path, "e", 25.0, 10.0, status="steady_one_sided")
    _mixture(tmp_path, "f", 31.0, 10.0)
    found = bracket_cost.certified_brackets([tmp_path, tmp_path], POWER)
    assert sorted(Path(p).parent.name for p, _, _ in found) == ["a", "b", "c", "f"]  # each once
    expected = bracket_cost.expected_equilibration(_config(22.0), [tmp_path], rates)
    assert expected.time == pytest.approx(360.0 / 0.1)  # median strain over γ̇(22°)
    assert "3 certified mixture(s)" in expected.source
    assert bracket_cost.expected_equilibration(_config(22.0), [tmp_path / "none"], rates) is None
    assert bracket_cost.expected_equilibration(_config(20.0), [tmp_path], rates) is None
    assert bracket_cost.shear_rate_at(23.5, rates) == pytest.approx(0.25)


def test_the_expectation_takes_the_strain_of_its_own_mass_ratio(tmp_path):
    """m_H 3 certified at strains 320, 400, 360 and m_H 2 at 900: a pending m_H 2 expects 900,
    a pending m_H 3 the m_H 3 median 360; an m_H 1.5 that ran to its cap (3200 at γ̇ 0.4,
    strain 1280) without a verdict makes a pending m_H 1.5 expect at least 1280; an m_H
    with neither takes the median of every certified one (380)."""
    rates = {22.0: 0.1, 25.0: 0.4, 28.0: 0.8}
    _mixture(tmp_path, "a", 25.0, 800.0, mass_ratio=3.0)
    _mixture(tmp_path, "b", 28.0, 500.0, mass_ratio=3.0)
    _mixture(tmp_path, "c", 26.5, 600.0, mass_ratio=3.0)
    _mixture(tmp_path, "d", 25.0, 2250.0, mass_ratio=2.0)
    _mixture(tmp_path, "e", 25.0, 3199.0, status="not_converged", mass_ratio=1.5)
    _mixture(tmp_path, "f", 25.0, 900.0, status="not_converged", mass_ratio=5.0)  # stopped early
    def at(mass_ratio):
        return bracket_cost.expected_equilibration(_config(22.0, mass_ratio), [tmp_path], rates)

    assert at(2.0).time == pytest.approx(900.0 / 0.1)
    assert "1 certified mixture(s) of its protocol at m_H 2" in at(2.0).source
    assert at(3.0).time == pytest.approx(360.0 / 0.1)
    assert at(1.5).time == pytest.approx(3199.0 * 0.4 / 0.1)
    assert "ran to its cap without a verdict" in at(1.5).source and "at least" in at(1.5).source
    assert at(5.0).time == pytest.approx(380.0 / 0.1)
    assert "4 certified mixture(s) of its protocol, median strain 380" in at(5.0).source
    # a second m_H 2 that ran to its cap is a lower bound on its strain (right-censored):
    # half the runs are past 900, so the median is at least 900
    _mixture(tmp_path, "g", 25.0, 3199.0, status="not_converged", mass_ratio=2.0)
    assert at(2.0).time == pytest.approx(900.0 / 0.1)
    assert "and 1 that ran to the cap without a verdict" in at(2.0).source
    assert "median strain at least 900" in at(2.0).source
    # a fields file without an equilibration time is no bracket to learn from
    _mixture(tmp_path, "h", 25.0, float("nan"), mass_ratio=2.0)
    assert at(2.0).time == pytest.approx(900.0 / 0.1)
    # a run ended at a low cap (θ 22° at 1050, end_equilibration: here strain 120) is a
    # bound below the certified ones and does not pull m_H 3's median down (the plain
    # median of 120, 320, 360, 400 would be 340)
    _mixture(tmp_path, "i", 25.0, 300.0, status="steady_one_sided", mass_ratio=3.0, cap=300.0)
    assert at(3.0).time == pytest.approx(360.0 / 0.1)
    assert "3 certified mixture(s) of its protocol at m_H 3 and 1 that ran to the cap" in at(3.0).source


def test_the_censored_median_is_kaplan_meier():
    """Without bounds it is the ordinary median; a bound below the exact values leaves it;
    bounds above the exact values move it up; only bounds give a lower bound."""
    import statistics
    for exact in ([320.0], [320.0, 400.0], [320.0, 400.0, 360.0], [1.0, 2.0, 3.0, 10.0]):
        assert bracket_cost.censored_median(exact, []) == (statistics.median(exact), False)
    assert bracket_cost.censored_median([927.0], [320.0]) == (927.0, False)  # not 623.5
    assert bracket_cost.censored_median([300.0, 320.0, 340.0], [1000.0, 1000.0]) == (340.0, False)
    assert bracket_cost.censored_median([300.0], [1000.0, 1000.0]) == (1000.0, True)
    assert bracket_cost.censored_median([], [1280.0]) == (1280.0, True)
    # the KM estimate by hand: exact 1, 3; bounds 2, 4, 5 -> S(1) = 4/5, S(3) = 4/5 * 2/3 = 0.53
    assert bracket_cost.censored_median([1.0, 3.0], [2.0, 4.0, 5.0]) == (5.0, True)
    # exact 1, 3, 6; bounds 2, 4 -> S(1) = 0.8, S(3) = 0.8 * 2/3 = 0.533, S(6) = 0 -> 6
    assert bracket_cost.censored_median([1.0, 3.0, 6.0], [2.0, 4.0]) == (6.0, False)


def test_an_adopted_copy_counts_once(tmp_path):
    """results/<scene>/mixture/<case>/fields.nc is the adopted copy of the published file: the
    same run, counted once (else every published mixture weighs twice against a new one)."""
    rates = {22.0: 0.1, 25.0: 0.4, 28.0: 0.8}
    published, results = tmp_path / "published", tmp_path / "results"
    _mixture(published, "a", 25.0, 800.0, mass_ratio=3.0)
    _mixture(published, "b", 28.0, 500.0, mass_ratio=3.0)
    _mixture(results, "a", 25.0, 800.0, mass_ratio=3.0)  # the copy
    _mixture(results, "c", 26.5, 600.0, mass_ratio=3.0)  # a new run
    found = bracket_cost.protocol_brackets([results, published], POWER)
    assert sorted(Path(b.path).parent.name for b in found) == ["a", "b", "c"]
    expected = bracket_cost.expected_equilibration(_config(22.0, 3.0), [results, published], rates)
    assert expected.time == pytest.approx(360.0 / 0.1)


def test_the_published_base_flows_shear_faster_on_steeper_slopes():
    rates = bracket_cost.bulk_shear_rates()
    thetas = sorted(rates)
    assert thetas[0] <= 22.0 and thetas[-1] >= 28.0
    assert np.all(np.diff([rates[t] for t in thetas]) > 0)
    # Bagnold: γ̇ grows with I(θ); from near the stopping angle it grows several-fold
    assert rates[28.0] / rates[22.0] > 3


def test_the_figure_set_prices_every_configured_mixture(monkeypatch):
    monkeypatch.chdir(PROJECT)
    config = load_config(PROJECT / "config.yaml")
    result = figure_set_estimate(config, [2, 64], CALIBRATION)
    mixtures = result["scenes"]["reference_mixtures"][2]["jobs"]
    names = {j.case for j in mixtures}
    assert {"theta22_mH3_fT0.5", "theta24_mH3_fT0.5", "theta26_mH3_fT0.5", "theta25_mH1.5_fT0.5",
            "theta25_mH3_fT0.75", "theta25_mH3_fT0.5"} <= names
    by_name = {j.case: j for j in mixtures}
    for job in mixtures:  # the new protocol's expectation, never above the upper bound
        assert "certified mixture(s) of its protocol" in job.expected_from
        assert job.equilibration_steps_expected <= job.equilibration_steps_max
    # a slower flow needs longer to the same strain
    assert (by_name["theta22_mH3_fT0.5"].equilibration_steps_expected
            > by_name["theta25_mH3_fT0.5"].equilibration_steps_expected
            > by_name["theta28_mH3_fT0.5"].equilibration_steps_expected)
    for cores in (2, 64):
        total = sum(result["scenes"][s][cores]["total_seconds_expected"] for s in result["scenes"])
        assert result["totals"][cores][0] == pytest.approx(total)
        assert result["totals"][cores][0] <= result["totals"][cores][1]
    assert result["totals"][64][0] < result["totals"][2][0]
    text = format_figure_set(result)
    assert "reference_mixtures" in text and "64 cores" in text
