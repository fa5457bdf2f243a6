"""Steady-state detection on synthetic equilibration histories."""

import numpy as np
import pytest

from analysis.fields import steady_state as ss

RNG = np.random.default_rng(0)


def test_relaxing_energy_becomes_steady_only_after_relaxation():
    t = np.arange(40.0)
    energy = 2.0 + 3.0 * np.exp(-t / 4.0) + 0.02 * RNG.standard_normal(t.size)
    assert ss.assess(energy[:8], window=6).status == ss.EVOLVING
    assert ss.assess(energy, window=6).status == ss.STEADY


def test_growing_energy_is_flagged_accelerating():
    energy = 1.0 + 0.2 * np.arange(20.0)
    assert ss.assess(energy, window=6).status == ss.EVOLVING
    assert ss.assess(energy, window=6, final=True).status == ss.ACCELERATING


def test_stopped_flow_is_jammed():
    energy = np.array([1.0, 0.3, 0.05, 1e-5])
    assert ss.assess(energy, window=6).status == ss.JAMMED


def test_drifting_profile_is_not_steady():
    energy = np.full(12, 2.0) + 0.01 * RNG.standard_normal(12)
    y = np.linspace(0, 1, 10)
    drifting = np.array([np.clip(0.5 + 0.05 * k * (0.5 - y), 0, 1) for k in range(12)])
    verdict = ss.assess(energy, drifting, window=8, final=True)
    assert verdict.status == ss.NOT_CONVERGED
    frozen = np.repeat(drifting[-1:], 12, axis=0) + 0.001 * RNG.standard_normal((12, 10))
    assert ss.assess(energy, frozen, window=8).status == ss.STEADY


def test_window_must_be_long_enough():
    with pytest.raises(ValueError, match="window"):
        ss.assess(np.ones(10), window=2)


def test_profile_relaxation_time_matches_an_exponential_approach():
    """f_k = f_ss + A exp(−t_k/τ) s(y): the RMS distance is A exp(−t/τ) rms(s), so the first
    segment within a threshold δ is the first t_k ≥ τ ln(A rms(s)/δ)."""
    y = np.linspace(0.05, 0.95, 10)
    steady = 0.5 + 0.3 * (0.5 - y)
    shape = np.cos(np.pi * y)
    times = np.arange(1, 201) * 5.0
    tau, amplitude, threshold = 120.0, 0.4, 0.01
    profiles = steady + amplitude * np.exp(-times[:, None] / tau) * shape
    rms_shape = np.sqrt(np.mean(shape**2))
    np.testing.assert_allclose(ss.profile_distance(profiles, steady),
                               amplitude * np.exp(-times / tau) * rms_shape, rtol=1e-12)
    crossing = tau * np.log(amplitude * rms_shape / threshold)
    expected = times[times >= crossing][0]
    assert ss.profile_relaxation_time(times, profiles, steady, threshold) == expected
    # a profile that never gets there has no relaxation time; NaN bins are left out
    assert np.isnan(ss.profile_relaxation_time(times, profiles + 0.1, steady, threshold))
    holed = profiles.copy()
    holed[:, 3] = np.nan
    # a fluctuation that dips inside and comes back out does not count
    bumped = profiles.copy()
    dip = np.searchsorted(times, expected) - 10
    bumped[dip] = steady
    assert ss.profile_relaxation_time(times, bumped, steady, threshold) == expected
    rms_kept = np.sqrt(np.mean(np.delete(shape, 3) ** 2))
    crossing = tau * np.log(amplitude * rms_kept / threshold)
    assert ss.profile_relaxation_time(times, holed, steady, threshold) == times[times >= crossing][0]


def test_a_transient_in_the_window_is_not_hidden_by_its_own_scatter():
    """A relaxation inside the window inflates the scatter within each half; the noise is
    the scatter about a fitted line, so the transient is still caught (the halves' own
    variances would call this window steady)."""
    rng = np.random.default_rng(3)
    k = np.arange(8.0)
    energy = 2.0 + 0.001 * rng.standard_normal(8)
    profiles = 0.5 + 0.3 * (1 - np.exp(-k / 2.0))[:, None] + 0.02 * rng.standard_normal((8, 40))
    verdict = ss.assess(energy, profiles, window=8, profile_tolerance=1e-6)
    assert verdict.status == ss.EVOLVING
    assert verdict.profile_change > 3 * verdict.profile_noise
    early, late = profiles[:4], profiles[4:]
    halves_noise = np.sqrt(np.mean(early.var(axis=0, ddof=1) / 4 + late.var(axis=0, ddof=1) / 4))
    assert verdict.profile_change < 3 * halves_noise  # what the old estimate passed


def test_separation_is_the_light_minus_heavy_centre_of_mass_height():
    y = np.array([0.5, 1.5, 2.5, 3.5])
    total = np.array([10.0, 10.0, 10.0, 10.0])
    heavy = np.array([10.0, 10.0, 0.0, 0.0])  # fully segregated: heavy at 1.0, light at 3.0
    assert ss.separation(y, heavy, total) == pytest.approx(2.0)
    assert ss.separation(y, total - heavy, total) == pytest.approx(-2.0)  # heavy on top
    assert ss.separation(y, 0.5 * total, total) == pytest.approx(0.0)  # mixed
    stacked = ss.separation(y, np.stack([heavy, 0.5 * total]), np.stack([total, total]))
    np.testing.assert_allclose(stacked, [2.0, 0.0])


def test_slow_segregation_is_steady_only_when_the_separation_stops_changing():
    """f(y) noise hides the late, slow part of a segregation; Δy does not."""
    rng = np.random.default_rng(4)
    t = np.arange(60.0)
    energy = 2.0 + 0.01 * rng.standard_normal(t.size)
    separation = 4.0 * (1 - np.exp(-t / 15.0)) + 0.01 * rng.standard_normal(t.size)
    profiles = 0.5 + 0.05 * rng.standard_normal((t.size, 10))  # noise only
    early = ss.assess(energy[:20], profiles[:20], window=8, separation=separation[:20])
    assert early.status == ss.EVOLVING and early.separation_change > 3 * early.separation_noise
    assert ss.assess(energy[:20], profiles[:20], window=8).status == ss.STEADY  # f alone: fooled
    late = ss.assess(energy, profiles, window=8, separation=separation)
    assert late.status == ss.STEADY


# ----------------------------------------------------------------------------- the bracket
def _approach(start_offset, n_segments, tau=10.0, noise=0.01, offset=0.0, seed=0):
    """Segment histories of f(y) (8 bulk bins) and Δy relaxing exponentially from
    ``start_offset`` away from a steady state (shifted by ``offset``), with noise."""
    rng = np.random.default_rng(seed)
    y = np.arange(8) + 0.5
    steady_f = 1.0 / (1.0 + np.exp(y - 4.0)) + offset
    steady_dy = 2.0 + 10 * offset
    t = np.arange(1, n_segments + 1, dtype=float)[:, None]
    decay = np.exp(-t / tau)
    f = steady_f + start_offset * (0.5 - steady_f) * decay + rng.normal(0, noise, (n_segments, 8))
    dy = steady_dy + start_offset * (-steady_dy) * decay[:, 0] + rng.normal(0, noise, n_segments)
    return f, dy


def test_bracket_certifies_two_starts_that_meet_from_opposite_sides():
    below = _approach(+1.0, 80, seed=1)   # from mixed: Δy rises to the steady value
    above = _approach(-0.6, 80, seed=2)   # from over-segregated: Δy falls to it
    verdict = ss.certify_bracket(*below, *above, window=8)
    assert verdict.bracketed and verdict.precise and verdict.agree
    assert verdict.status == ss.STEADY
    assert verdict.separation[0] == pytest.approx(2.0, abs=0.02)


def test_bracket_is_not_met_while_the_sides_still_approach():
    below, above = _approach(+1.0, 15, seed=1), _approach(-0.6, 15, seed=2)
    verdict = ss.certify_bracket(*below, *above, window=8)
    assert not verdict.agree and verdict.status == ss.EVOLVING


def test_two_noisy_short_runs_cannot_agree_by_being_noisy():
    below = _approach(+1.0, 80, noise=0.12, seed=3)
    above = _approach(-0.6, 80, noise=0.12, seed=4)
    verdict = ss.certify_bracket(*below, *above, window=4)
    assert verdict.agree  # they do agree, within their large errors
    assert not verdict.precise and verdict.status == ss.EVOLVING


def test_two_different_states_are_never_certified():
    below = _approach(+1.0, 120, seed=5)
    above = _approach(-0.6, 120, offset=0.04, seed=6)
    for n in (40, 80, 120):
        verdict = ss.certify_bracket(below[0][:n], below[1][:n], above[0][:n],
                                               above[1][:n], window=8)
        assert verdict.status == ss.EVOLVING and not verdict.agree


def test_two_starts_from_the_same_side_are_not_a_bracket():
    """Both from below, converged and in agreement: still no bracket, so not certified."""
    first = _approach(+1.0, 100, seed=7)
    second = _approach(+0.5, 100, tau=12.0, seed=8)
    verdict = ss.certify_bracket(*first, *second, window=8)
    assert verdict.agree and verdict.precise
    assert not verdict.bracketed and verdict.status == ss.EVOLVING


def test_bins_of_one_species_only_do_not_blind_the_profile_test():
    """A bulk bin with f = 1 in every segment of both sides has zero error: it must count as
    agreeing (z = 0), not make the profile test NaN (which never agrees)."""
    below = _approach(+1.0, 80, seed=1)
    above = _approach(-0.6, 80, seed=2)
    for f in (below[0], above[0]):
        f[:, 0] = 1.0
    verdict = ss.certify_bracket(*below, *above, window=8)
    assert np.isfinite(verdict.profile_z) and verdict.status == ss.STEADY
    above[0][:, 0] = 0.9  # the same noiseless bin, different on the two sides: disagreement
    different = ss.certify_bracket(*below, *above, window=8)
    assert different.profile_z > 100 and not different.agree


def test_correlated_segments_widen_the_window_errors_by_the_root_of_the_inefficiency():
    below, above = _approach(+1.0, 80, seed=1), _approach(-0.6, 80, seed=2)
    plain = ss.certify_bracket(*below, *above, window=8)
    correlated = ss.certify_bracket(*below, *above, window=8, inefficiency=9.0)
    assert np.allclose(correlated.separation_error, 3 * np.asarray(plain.separation_error))
    assert np.allclose(correlated.profile_error, 3 * np.asarray(plain.profile_error))
    assert correlated.inefficiency == 9.0


def test_two_bracketing_starts_within_the_precision_are_certified_whatever_their_errors():
    """The state lies between two starts from opposite sides: once they are within the
    precision of each other it is known to that precision (model-free)."""
    below, above = _approach(+1.0, 80, noise=0.004, seed=9), _approach(-0.6, 80, noise=0.004, seed=10)
    verdict = ss.certify_bracket(*below, *above, window=8, inefficiency=400.0)
    assert not verdict.precise  # the correlated errors alone would not certify
    assert verdict.converged and verdict.status == ss.STEADY


def test_converged_starts_from_one_side_are_still_not_certified():
    first, second = _approach(+1.0, 100, noise=0.004, seed=7), _approach(+0.5, 100, tau=12.0, noise=0.004, seed=8)
    verdict = ss.certify_bracket(*first, *second, window=8)
    assert not verdict.bracketed and not verdict.converged and verdict.status == ss.EVOLVING


def test_the_pooled_inefficiency_of_ar1_segment_series():
    from analysis.fields.correlation import pooled_inefficiency

    rng = np.random.default_rng(4)
    series = []
    for _ in range(2):
        x = np.zeros(400)
        for i in range(1, 400):
            x[i] = 0.7 * x[i - 1] + rng.normal()
        series.append(12.0 + 0.01 * np.arange(400) + 0.05 * x)  # a slow drift, correlated noise
    g = pooled_inefficiency(series)  # the last 100 segments of each, about a line
    assert 3.0 < g < 9.0  # (1 + a)/(1 - a) = 5.7
    assert np.isnan(pooled_inefficiency([s[:5] for s in series]))
