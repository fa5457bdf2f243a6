"""Detection of the steady state of a chute flow (§2: "constant kinetic energy and a
time-invariant number fraction profile of heavy particles").

The equilibration run is cut into segments of equal length; for each segment we have the
mean kinetic energy per flowing particle and (for mixtures) the heavy number-fraction profile
f(y).  Over the last ``window`` segments (split into an early and a late half) the flow is

* ``jammed`` when the kinetic energy per particle has fallen below ``jam_energy``;
* ``steady`` when the change of the mean kinetic energy between the halves is within three
  standard errors *or* below ``energy_tolerance`` (relative), the RMS change of f(y) between
  the halves is within three standard errors or below ``profile_tolerance`` (absolute), and
  (mixtures) the change of the segregation order parameter — the centre-of-mass height of
  the light particles minus that of the heavy ones, Δy — is within three standard errors
  or below ``separation_tolerance`` (in d);
* otherwise still evolving; at the end of the longest allowed equilibration an evolving flow
  whose kinetic energy still grows significantly (relative growth above the tolerance and
  above its noise over the window) is ``accelerating``, else ``not_converged``.

The standard errors come from the scatter of the segments about a straight line fitted over
the window, not about each half's mean: a slow drift inflates the scatter within each half
and would otherwise hide itself.  Δy averages over all particles, so it resolves a slow
segregation that the per-bin f(y) (noisy, RMS over bins) cannot: in a 10 d × 10 d, H = 10
heavy-on-top run, the halves test on f(y) alone passed at 400 (d/g)^½ with the profile still
0.25 away from its steady state (benchmarks/warm_start.py).
"""

from __future__ import annotations

import math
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
    separation_change: float = float("nan")
    separation_noise: float = float("nan")
    details: dict = field(default_factory=dict)


def _halves(values: np.ndarray):
    n = len(values)
    half = n // 2
    return values[:half], values[n - half:]


def _change_and_noise(values: np.ndarray):
    """Change of the mean between the halves of ``values`` (segments along axis 0) and its
    standard error, from the residual scatter about a straight line over all segments."""
    early, late = _halves(values)
    change = np.mean(late, axis=0) - np.mean(early, axis=0)
    n = len(values)
    t = np.arange(n, dtype=float)
    design = np.column_stack([np.ones(n), t])
    coefficients, *_ = np.linalg.lstsq(design, values.reshape(n, -1), rcond=None)
    residual = values.reshape(n, -1) - design @ coefficients
    sigma = np.sqrt(np.sum(residual**2, axis=0) / (n - 2)).reshape(values.shape[1:])
    noise = sigma * np.sqrt(1.0 / len(early) + 1.0 / len(late))
    return change, noise


def assess(kinetic_energy, profiles=None, window: int = 6, energy_tolerance: float = 0.03,
           profile_tolerance: float = 0.03, jam_energy: float = 1e-3,
           final: bool = False, separation=None,
           separation_tolerance: float = 0.02) -> SteadyStateVerdict:
    """Verdict on the last ``window`` segments of an equilibration run.

    Parameters
    ----------
    kinetic_energy : (n_segments,) mean kinetic energy per flowing particle, m_L g d
    profiles : (n_segments, n_bins) heavy number fraction per bin, or None (one species)
    separation : (n_segments,) segregation order parameter Δy (see :func:`separation`), d,
        or None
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
    change, noise = _change_and_noise(energy[-window:])
    relative = abs(change) / max(abs(np.mean(energy[-window:])), 1e-300)
    energy_steady = abs(change) <= 3.0 * noise or relative <= energy_tolerance
    verdict = SteadyStateVerdict(EVOLVING, energy_change=float(change),
                                 energy_noise=float(noise))
    profile_steady = True
    if profiles is not None:
        profiles = np.asarray(profiles, dtype=float)[-window:]
        keep = np.all(np.isfinite(profiles), axis=0)
        if np.any(keep):
            p_change, p_noise = _change_and_noise(profiles[:, keep])
            rms_change = float(np.sqrt(np.mean(p_change**2)))
            rms_noise = float(np.sqrt(np.mean(p_noise**2)))
            verdict.profile_change, verdict.profile_noise = rms_change, rms_noise
            profile_steady = rms_change <= 3.0 * rms_noise or rms_change <= profile_tolerance
    separation_steady = True
    if separation is not None:
        s_change, s_noise = _change_and_noise(np.asarray(separation, dtype=float)[-window:])
        verdict.separation_change, verdict.separation_noise = float(s_change), float(s_noise)
        separation_steady = (abs(s_change) <= 3.0 * s_noise
                             or abs(s_change) <= separation_tolerance)
    if energy_steady and profile_steady and separation_steady:
        verdict.status = STEADY
    elif final:
        growing = change > 3.0 * noise and relative > energy_tolerance
        verdict.status = ACCELERATING if growing else NOT_CONVERGED
    return verdict


def separation(bin_centres, heavy_counts, total_counts) -> np.ndarray:
    """Segregation order parameter Δy = ȳ_light − ȳ_heavy from binned number densities.

    ``heavy_counts`` and ``total_counts`` are (..., n_bins) (number densities or counts per
    bin); ȳ_s = Σ y n_s / Σ n_s.  Δy > 0 when the heavy particles lie lower (the segregated
    state of §4), < 0 for a heavy-on-top start, 0 when mixed.
    """
    y = np.asarray(bin_centres, dtype=float)
    heavy = np.nan_to_num(np.asarray(heavy_counts, dtype=float))
    light = np.nan_to_num(np.asarray(total_counts, dtype=float)) - heavy
    return (light @ y) / light.sum(axis=-1) - (heavy @ y) / heavy.sum(axis=-1)


def profile_distance(profiles, reference) -> np.ndarray:
    """RMS distance sqrt(mean_y (f_k(y) − f_ref(y))²) of each profile f_k from ``reference``.

    ``profiles`` is (n_segments, n_bins); bins where the reference or a profile is not
    finite are left out of that profile's mean.
    """
    profiles = np.atleast_2d(np.asarray(profiles, dtype=float))
    diff = profiles - np.asarray(reference, dtype=float)[None, :]
    with np.errstate(invalid="ignore"):
        return np.sqrt(np.nanmean(diff**2, axis=1))


def profile_relaxation_time(times, profiles, reference, threshold: float) -> float:
    """Time from which f(y) stays within ``threshold`` (RMS) of its steady profile.

    A detector-independent measure of the time to steady state: the first entry of
    ``times`` from which this and every later profile lie within ``threshold`` of
    ``reference`` (a first crossing alone would count a fluctuation that dips below and
    comes back out; use a threshold of a few times the segment-profile noise, so that only
    a converged profile passes).  NaN if the last profile is still outside.
    """
    distance = profile_distance(profiles, reference)
    outside = np.flatnonzero(~(distance <= threshold))
    if outside.size and outside[-1] == distance.size - 1:
        return float("nan")
    first = outside[-1] + 1 if outside.size else 0
    return float(np.asarray(times, dtype=float)[first])


# ----------------------------------------------------------------------------- the bracket
ONE_SIDED = "steady_one_sided"


@dataclass
class BracketVerdict:
    """Two starts on opposite sides of the steady state compared over their last segments.

    ``status`` is :data:`STEADY` (certified: the two agree within their errors, each is
    precise enough, and their starts lie on opposite sides of the common state) or
    :data:`EVOLVING`.  A caller that runs out of time reports a side that passed its own
    drift test (:func:`assess`) as :data:`ONE_SIDED`, never as certified.
    """

    status: str
    separation: tuple = (float("nan"), float("nan"))
    separation_error: tuple = (float("nan"), float("nan"))
    separation_z: float = float("nan")
    profile_error: tuple = (float("nan"), float("nan"))
    profile_z: float = float("nan")
    bracketed: bool = False
    precise: bool = False
    agree: bool = False
    converged: bool = False
    inefficiency: float = float("nan")
    #: the powered straddle test (:func:`straddle`; NaN / "not tested" under the one-segment
    #: sign test)
    start_offset: tuple = (float("nan"), float("nan"))
    start_offset_error: tuple = (float("nan"), float("nan"))
    start_offset_z: tuple = (float("nan"), float("nan"))
    missing_start: str = "not tested"


#: z a start's early offset from the common value must reach, with the sign opposite to the
#: other start's, in the powered straddle test (:func:`straddle`): a start that truly lies on
#: the wrong side, or at the steady state, passes with probability ≤ 2.3 % (one-sided normal)
STRADDLE_Z = 2.0


def straddle(scaled_a, scaled_b, window: int, segments: int, inefficiency: float,
             z_min: float = STRADDLE_Z, span: int = 100) -> dict:
    """The powered straddle test: does the steady state lie between the two starts?

    Each start approaches the steady state S monotonically from its own side (relaxation),
    so a start that began above S descends and one that began below rises, and S lies
    between their current values.  The test measures each start's own drift: the offset
    o = m₀ − m of its early mean m₀ (over its first ``segments`` segments) from its mean m
    over its last n segments (n the larger of ``window`` and ``segments``, not overlapping
    the early ones), with the error σ_o = σ₁ (g/segments + g/n)^½
    (σ₁ the per-segment scatter about a line over the last ``span`` segments that the early
    ones do not overlap, g the statistical inefficiency).  S is shown to lie between the
    starts when one start's o/σ_o ≥ ``z_min`` (it descended: it began above) and the other's
    ≤ −``z_min`` (it rose: it began below).  A start that began at S, or on the other side,
    reads ≥ ``z_min`` or ≤ −``z_min`` the wrong way with probability ≤ 2.3 % (``z_min`` 2).

    Each start is compared with itself, not with the common value (m_a + m_b)/2: while the
    slower start is still on its way the common value lies off S toward it, and a start that
    began at S then reads as an offset of half the other's remaining gap (on synthetic pairs
    with one start at S, half of them "straddled" that way: tests/test_bracket_power.py).
    The coordinate is the caller's (Δy/ȳ in the bracket: the early layer's dilation cancels).

    Returns ``start_offset``, ``start_offset_error``, ``start_offset_z`` (one per start),
    ``bracketed`` and ``missing_start`` (``"none"`` when bracketed; else which start the pair
    lacks: ``"above"`` or ``"below"`` the steady state, or ``"both"``)."""
    g = inefficiency if inefficiency == inefficiency and inefficiency > 1 else 1.0
    offsets, errors = [], []
    for x in (np.asarray(scaled_a, dtype=float), np.asarray(scaled_b, dtype=float)):
        k = min(segments, len(x))
        last = max(4, min(max(window, k), len(x) - k))
        final, _ = window_mean(x, last)
        scatter_span = max(4, min(span, len(x) - k))
        _, error = window_mean(x, scatter_span)
        per_segment = float(error) * math.sqrt(scatter_span)
        offsets.append(float(np.mean(x[:k]) - final))
        errors.append(per_segment * math.sqrt(g / k + g / last))
    z = [o / e if e > 0 else math.copysign(math.inf, o) for o, e in zip(offsets, errors)]
    above, below = max(z) >= z_min, min(z) <= -z_min
    missing = "none" if above and below else "both" if not (above or below) else (
        "below" if above else "above")
    return {"start_offset": tuple(offsets), "start_offset_error": tuple(errors),
            "start_offset_z": tuple(float(v) for v in z), "bracketed": bool(above and below),
            "missing_start": missing}


def window_mean(values, window: int):
    """Mean over the last ``window`` segments (axis 0) and its standard error, from the
    scatter of the segments about a straight line fitted over the window (a drift does not
    count as noise)."""
    values = np.asarray(values, dtype=float)[-window:]
    n = len(values)
    t = np.arange(n, dtype=float)
    design = np.column_stack([np.ones(n), t])
    flat = values.reshape(n, -1)
    coefficients, *_ = np.linalg.lstsq(design, flat, rcond=None)
    sigma = np.sqrt(np.sum((flat - design @ coefficients) ** 2, axis=0) / (n - 2))
    return values.mean(axis=0), (sigma / np.sqrt(n)).reshape(values.shape[1:])


def certify_bracket(profiles_a, separation_a, profiles_b, separation_b, window: int,
                    precision: float = 0.02, separation_precision: float = 0.05,
                    z_max: float = 3.0, profile_z_max: float = 2.0, heights_a=None,
                    heights_b=None, inefficiency: float = float("nan"),
                    straddle_segments: int | None = None,
                    straddle_z: float = STRADDLE_Z) -> BracketVerdict:
    """Certify a steady state from two starts on opposite sides of it (the bracket).

    Each side gives its segment history of f(y) over the bulk bins (``profiles_*``,
    (n_segments, n_bins)) and of Δy (``separation_*``, (n_segments,)).  Over the last
    ``window`` segments of each side (:func:`window_mean`) the state is certified when

    * both sides are precise: the RMS standard error of the bulk f(y) is at most
      ``precision`` and that of Δy at most ``separation_precision`` (d), so that two short
      noisy runs cannot agree by being noisy;
    * they agree: |Δy_a − Δy_b| ≤ ``z_max`` combined errors, and the RMS over the bulk bins of
      (f_a − f_b)/σ is at most ``profile_z_max`` (about 1 for two samples of one profile);
    * they bracket it: the first segment's Δy of one side lies below the common Δy and of the
      other above (two starts from the same side may agree while both still approach).
      With ``heights_*`` (the mean height of all flowing particles per segment) the test
      uses Δy/ȳ, which a dilated early layer (a spin-up at a steeper angle) does not
      change.  With ``straddle_segments`` the one-segment sign test is replaced by the
      powered test of :func:`straddle` (each start's mean over its first
      ``straddle_segments`` segments differs from its own window mean by at least
      ``straddle_z`` errors, one descending and the other rising).

    Successive segments are correlated: with ``inefficiency`` g (the statistical
    inefficiency of the segment series, :func:`analysis.fields.correlation.pooled_inefficiency`)
    every window error is σ/√n × √g (NaN: not estimated, σ/√n).

    Model-free certification: two starts that bracket the state hold it between them, so
    once they are within the precision of each other (|Δy_a − Δy_b| ≤
    ``separation_precision`` and the RMS of f_a − f_b over the bulk ≤ ``precision``) the
    state is known to that precision whatever their errors (``converged``; also STEADY).
    """
    if window < 4:
        raise ValueError(f"bracket window must span at least 4 segments, got {window}")
    histories = [(np.asarray(profiles_a, dtype=float), np.asarray(separation_a, dtype=float)),
                 (np.asarray(profiles_b, dtype=float), np.asarray(separation_b, dtype=float))]
    if any(len(s) < window for _, s in histories):
        return BracketVerdict(EVOLVING)
    inflation = math.sqrt(inefficiency) if inefficiency == inefficiency and inefficiency > 1 else 1.0
    means, errors, f_means, f_errors = [], [], [], []
    for profiles, separations in histories:
        m, e = window_mean(separations, window)
        means.append(float(m))
        errors.append(float(e) * inflation)
        fm, fe = window_mean(profiles, window)
        f_means.append(fm)
        f_errors.append(fe * inflation)
    keep = np.isfinite(f_means[0]) & np.isfinite(f_means[1])
    keep &= np.isfinite(f_errors[0]) & np.isfinite(f_errors[1])
    profile_error = tuple(float(np.sqrt(np.mean(fe[keep] ** 2))) if keep.any() else float("inf")
                          for fe in f_errors)
    combined = np.hypot(errors[0], errors[1])
    separation_z = abs(means[0] - means[1]) / combined if combined > 0 else float("inf")
    sigma = np.hypot(f_errors[0][keep], f_errors[1][keep])
    difference = f_means[0][keep] - f_means[1][keep]
    # a bin holding one species only in every segment of both sides (f = 0 or 1 exactly) has
    # no noise: it agrees when both sides hold the same, and disagrees infinitely otherwise
    with np.errstate(divide="ignore", invalid="ignore"):
        z = np.where(sigma > 0, difference / np.where(sigma > 0, sigma, 1.0),
                     np.where(difference == 0, 0.0, np.inf))
    profile_z = float(np.sqrt(np.mean(z**2))) if keep.any() else float("inf")
    if heights_a is not None and heights_b is not None:
        scaled = [s / np.asarray(h, dtype=float)
                  for (_, s), h in zip(histories, (heights_a, heights_b))]
    else:
        scaled = [s for _, s in histories]
    if straddle_segments is None:
        common = 0.5 * (np.mean(scaled[0][-window:]) + np.mean(scaled[1][-window:]))
        starts = [s[0] - common for s in scaled]
        sides = {"bracketed": bool(starts[0] * starts[1] < 0)}
    else:
        sides = straddle(scaled[0], scaled[1], window, straddle_segments, inefficiency,
                         straddle_z)
    verdict = BracketVerdict(
        EVOLVING, separation=tuple(means), separation_error=tuple(errors),
        separation_z=float(separation_z), profile_error=profile_error, profile_z=profile_z,
        **sides,
        precise=bool(max(profile_error) <= precision and max(errors) <= separation_precision),
        agree=bool(separation_z <= z_max and profile_z <= profile_z_max),
        inefficiency=float(inefficiency))
    rms_difference = float(np.sqrt(np.mean(difference**2))) if keep.any() else float("inf")
    verdict.converged = bool(verdict.bracketed and abs(means[0] - means[1]) <= separation_precision
                             and rms_difference <= precision)
    if verdict.bracketed and ((verdict.precise and verdict.agree) or verdict.converged):
        verdict.status = STEADY
    return verdict
