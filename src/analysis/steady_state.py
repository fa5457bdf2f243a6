"""Detection of the steady state of a chute flow (§2: "constant kinetic energy and a
time-invariant number fraction profile of heavy particles").

The equilibration run is cut into segments of equal length; for each segment we have the
mean kinetic energy per flowing particle and (for mixtures) the heavy number-fraction profile
f(y).  Over the last ``window`` segments (split into an early and a late half) the flow is

* ``jammed`` when the kinetic energy per particle has fallen below ``jam_energy``;
* ``steady`` when the change of the mean kinetic energy between the halves is within three
  standard errors of the segment scatter *or* below ``energy_tolerance`` (relative), and the
  RMS change of f(y) between the halves is within three standard errors or below
  ``profile_tolerance`` (absolute);
* otherwise still evolving; at the end of the longest allowed equilibration an evolving flow
  whose kinetic energy still grows significantly (relative growth above the tolerance and
  above its noise over the window) is ``accelerating``, else ``not_converged``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

STEADY = "steady"
JAMMED = "jammed"
ACCELERATING = "accelerating"
NOT_CONVERGED = "not_converged"
EVOLVING = "evolving"


@dataclass
class SteadyStateVerdict:
    status: str
    energy_change: float = float("nan")
    energy_noise: float = float("nan")
    profile_change: float = float("nan")
    profile_noise: float = float("nan")
    details: dict = field(default_factory=dict)


def _halves(values: np.ndarray):
    n = len(values)
    half = n // 2
    return values[:half], values[n - half:]


def _change_and_noise(early: np.ndarray, late: np.ndarray):
    change = np.mean(late, axis=0) - np.mean(early, axis=0)
    noise = np.sqrt(np.var(early, axis=0, ddof=1) / len(early)
                    + np.var(late, axis=0, ddof=1) / len(late))
    return change, noise


def assess(kinetic_energy, profiles=None, window: int = 6, energy_tolerance: float = 0.03,
           profile_tolerance: float = 0.03, jam_energy: float = 1e-3,
           final: bool = False) -> SteadyStateVerdict:
    """Verdict on the last ``window`` segments of an equilibration run.

    Parameters
    ----------
    kinetic_energy : (n_segments,) mean kinetic energy per flowing particle, m_L g d
    profiles : (n_segments, n_bins) heavy number fraction per bin, or None (one species)
    final : True at the end of the longest allowed equilibration (then an evolving flow is
        classified as ``accelerating`` or ``not_converged``)
    """
    energy = np.asarray(kinetic_energy, dtype=float)
    if window < 4:
        raise ValueError(f"steady-state window must span at least 4 segments, got {window}")
    if energy.size and energy[-1] < jam_energy:
        return SteadyStateVerdict(JAMMED, details={"kinetic_energy": float(energy[-1])})
    if energy.size < window:
        return SteadyStateVerdict(NOT_CONVERGED if final else EVOLVING)
    early, late = _halves(energy[-window:])
    change, noise = _change_and_noise(early, late)
    relative = abs(change) / max(abs(np.mean(energy[-window:])), 1e-300)
    energy_steady = abs(change) <= 3.0 * noise or relative <= energy_tolerance
    verdict = SteadyStateVerdict(EVOLVING, energy_change=float(change),
                                 energy_noise=float(noise))
    profile_steady = True
    if profiles is not None:
        profiles = np.asarray(profiles, dtype=float)[-window:]
        keep = np.all(np.isfinite(profiles), axis=0)
        if np.any(keep):
            p_early, p_late = _halves(profiles[:, keep])
            p_change, p_noise = _change_and_noise(p_early, p_late)
            rms_change = float(np.sqrt(np.mean(p_change**2)))
            rms_noise = float(np.sqrt(np.mean(p_noise**2)))
            verdict.profile_change, verdict.profile_noise = rms_change, rms_noise
            profile_steady = rms_change <= 3.0 * rms_noise or rms_change <= profile_tolerance
    if energy_steady and profile_steady:
        verdict.status = STEADY
    elif final:
        growing = change > 3.0 * noise and relative > energy_tolerance
        verdict.status = ACCELERATING if growing else NOT_CONVERGED
    return verdict
