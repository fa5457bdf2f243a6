"""Steady-state detection on synthetic equilibration histories."""

import numpy as np
import pytest

from analysis import steady_state as ss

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
