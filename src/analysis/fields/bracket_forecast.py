"""How far the two starts of a bracket are from agreeing, and the time they would need.

A bracketed mixture (:mod:`analysis.dem.bracket`) is certified once its two starts, run from
opposite sides of the steady state, agree on the segregation order parameter
Δy = ȳ_light − ȳ_heavy and on f(y) (:func:`analysis.fields.steady_state.certify_bracket`).
A bracket that reaches its longest equilibration first is not certified, and what a reader
then needs is how far apart the starts still are, how precisely a window of segments
measures Δy (the noise floor), and how much longer they would have to run.  The same
numbers, read from the checkpoints of a running or packed case (``python -m
analysis.campaign forecast``, :mod:`analysis.campaign.progress`), say whether it can finish
within its budget.

From the two starts' Δy histories (one segment mean per equilibration segment, in
lockstep), with the upper start the one whose first Δy is larger:

* the gap G = Δy_upper − Δy_lower of the window means over the last ``window`` segments,
  and the noise floor ε_s: each start's window error, σ/√n about a line over the window
  times √g, g the pooled statistical inefficiency of the two series
  (:func:`analysis.fields.correlation.pooled_inefficiency`), as in ``certify_bracket``;
* the threshold G*: the gap at which ``certify_bracket`` lets the two agree on Δy, the
  looser of its two tests: G* = max(separation_precision, z_max · sqrt(ε_upper² + ε_lower²)).
  The f(y) tests come on top, so a time to reach G* is the least time to certification;
* the time to G*, three ways, from the segment-by-segment gap G_k at times t_k (every fit's
  standard errors widened by √g of its own residuals: successive segments are correlated):

  1. at the present rate: a line fitted to the last ``span`` segments of G_k, time
     (G − G*)/(−slope).  A relaxation decelerates, so this undershoots (up to the noise of
     a slope over a few correlated segments: its error is stated);
  2. relaxation to agreement, the bracket's premise (one state approached from both
     sides): G(t) = B e^{−t/τ} fitted to the whole history, time τ ln(B/G*) − t_now;
  3. free relaxation G(t) = G_∞ + B e^{−t/τ}: when G_∞ exceeds G* by more than two of its
     standard errors, the two starts approach different states over the span of the
     history (one arrested, or a slower process than either fit sees): the forecast of 2
     is then not supported by the data (``outlook`` ``levelling_off``).

``outlook``: ``agreed`` (|G| ≤ G*), ``closing`` (the relaxation fit decays and the free fit
allows agreement), ``levelling_off`` (see 3), ``not_closing`` (no decaying fit, or the
gap widens at the present rate by more than two of its standard errors) or ``crossed``.

Crossed starts (G < −G*: the start that began above now lies below the other, by more than
the threshold): each has passed the other's level, so the steady state lies between their
window means, and what keeps them apart is their wander, not a relaxation still to come —
the fits 2 and 3, which model a gap decaying from the side it started on, do not apply
(their numbers are NaN).  The time to agreement is then the present rate's alone, on |G|:
(|G| − G*)/(−d|G|/dt), infinite when |G| is not shrinking.  (Before this case was told
apart the present rate's time came out negative: m_H 1.5 at t = 1700, gap −0.15 d, read
"−2028 more".)
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np
from scipy.optimize import OptimizeWarning, curve_fit

from analysis.fields.correlation import correlated_mean, pooled_inefficiency
from analysis.fields.steady_state import window_mean

#: segments of the gap over which its present closing rate is fitted
RATE_SPAN = 30
#: the z of certify_bracket's agreement test on Δy (its default)
Z_MAX = 3.0
#: the free fit's asymptote must exceed the threshold by this many standard errors before
#: the two starts are said to level off apart
LEVEL_OFF_SIGMAS = 2.0

AGREED, CLOSING, LEVELLING_OFF, NOT_CLOSING, CROSSED = (
    "agreed", "closing", "levelling_off", "not_closing", "crossed")


@dataclass(frozen=True)
class BracketForecast:
    """See the module; times are simulated time (d/g)^½, lengths d."""

    time: float                  #: time of the last segment
    segments: int
    upper: int                   #: index (0 or 1) of the start above
    gap: float
    gap_error: float
    noise_floor: tuple           #: window error of Δy of (upper, lower)
    inefficiency: float
    threshold: float
    closing_rate: float          #: −dG/dt over the last RATE_SPAN segments (−d|G|/dt crossed)
    closing_rate_error: float
    time_at_present_rate: float  #: more time to G* at that rate (undershoots a relaxation)
    relaxation_time: float       #: τ of G = B e^{−t/τ}
    relaxation_time_error: float
    time_to_agree: float         #: more time to G* on that relaxation
    free_asymptote: float        #: G_∞ of G = G_∞ + B e^{−t/τ}
    free_asymptote_error: float
    outlook: str

    def total_time_to_agree(self) -> float:
        return self.time + self.time_to_agree

    def relaxation_determined(self) -> bool:
        """τ of the relaxation fit is a number: finite, with an error below it."""
        return (math.isfinite(self.relaxation_time) and math.isfinite(self.relaxation_time_error)
                and 0 < self.relaxation_time_error < self.relaxation_time)

    def summary(self) -> str:
        """One line for the case table and the headline."""
        text = (f"gap {self.gap:.2f} ± {self.gap_error:.2f} d at t = {self.time:.0f} "
                f"(agreement at ≤ {self.threshold:.2f} d; noise floor "
                f"{self.noise_floor[0]:.3f} / {self.noise_floor[1]:.3f} d, g = {self.inefficiency:.1f})")
        if self.outlook == AGREED:
            return text + ": agreed on Δy"
        if self.outlook == NOT_CLOSING:
            return text + f": not closing (rate {self.closing_rate:.2g} ± {self.closing_rate_error:.1g} d per (d/g)^½)"
        if self.outlook == CROSSED:
            text += ("; crossed: the start that began above lies below the other, so the steady "
                     "state lies between them and the gap is their wander; |gap| ")
            if math.isinf(self.time_at_present_rate):
                return text + (f"not shrinking (closing rate {self.closing_rate:.2g} ± "
                               f"{self.closing_rate_error:.1g} d per (d/g)^½)")
            return text + (f"closing {self.closing_rate:.2g} ± {self.closing_rate_error:.1g} d per "
                           f"(d/g)^½: {self.time_at_present_rate:.0f} more at that rate "
                           f"(t ≈ {self.total_time_to_agree():.0f})")
        text += (f"; closing {self.closing_rate:.2g} ± {self.closing_rate_error:.1g} d per (d/g)^½: "
                 f"{self.time_at_present_rate:.0f} more at that rate; ")
        if self.relaxation_determined():
            text += (f"relaxation τ = {self.relaxation_time:.0f} ± "
                     f"{self.relaxation_time_error:.0f}: {self.time_to_agree:.0f} more "
                     f"(t ≈ {self.total_time_to_agree():.0f})")
        else:  # a gap that has not closed measurably: a fitted τ of 10⁹ says nothing
            text += "relaxation τ not determined yet (its fit's error exceeds it)"
        if self.outlook == LEVELLING_OFF:
            text += (f"; but the free fit levels off at G = {self.free_asymptote:.2f} ± "
                     f"{self.free_asymptote_error:.2f} d: no agreement within the history's span")
        return text


def _decay(t, amplitude, tau):
    with np.errstate(over="ignore"):  # a trial τ < 0 of the fit
        return amplitude * np.exp(-t / tau)


def _free_decay(t, final, amplitude, tau):
    return final + _decay(t, amplitude, tau)


def _correlation_inflation(residuals) -> float:
    """√g of a fit's residuals (g their statistical inefficiency): the factor by which
    correlated residuals widen the least-squares errors, which assume independent ones."""
    g = correlated_mean(np.asarray(residuals, dtype=float)).statistical_inefficiency
    return math.sqrt(g) if g == g and g > 1 else 1.0


def _fit(function, t, y, guess):
    """Parameters of a least-squares fit and their standard errors, widened by the
    correlation of the residuals (:func:`_correlation_inflation`); NaN where it fails."""
    try:
        with warnings.catch_warnings():  # an undetermined covariance gives inf errors
            warnings.simplefilter("ignore", OptimizeWarning)
            p, cov = curve_fit(function, t, y, p0=guess, maxfev=20000)
    except (RuntimeError, ValueError):
        return np.full(len(guess), np.nan), np.full(len(guess), np.nan)
    with np.errstate(invalid="ignore"):
        error = np.sqrt(np.diag(cov))
    return p, error * _correlation_inflation(y - function(t, *p))


def forecast(times, separation_a, separation_b, window: int, separation_precision: float,
             z_max: float = Z_MAX, rate_span: int = RATE_SPAN) -> BracketForecast:
    """The forecast of a bracket from both starts' Δy per segment (``separation_*``, same
    length) at segment end times ``times`` (see the module)."""
    t = np.asarray(times, dtype=float)
    series = [np.asarray(separation_a, dtype=float), np.asarray(separation_b, dtype=float)]
    if not (len(t) == len(series[0]) == len(series[1])):
        raise ValueError(f"the bracket's histories differ in length: {len(t)} times, "
                         f"{len(series[0])} and {len(series[1])} segments")
    if window < 4 or len(t) < max(window, 4):
        raise ValueError(f"a forecast needs at least {max(window, 4)} segments and a window of "
                         f"at least 4, got {len(t)} segments, window {window}")
    upper = 0 if series[0][0] >= series[1][0] else 1
    high, low = series[upper], series[1 - upper]
    g = pooled_inefficiency([high, low])
    inflation = math.sqrt(g) if g == g and g > 1 else 1.0
    means, floors = [], []
    for s in (high, low):
        m, e = window_mean(s, window)
        means.append(float(m))
        floors.append(float(e) * inflation)
    gap = means[0] - means[1]
    gap_error = math.hypot(*floors)
    threshold = max(float(separation_precision), z_max * gap_error)

    history = high - low
    span = min(rate_span, len(t))
    recent_t, recent = t[-span:], history[-span:]
    slope, cov = np.polyfit(recent_t, recent, 1, cov=True)
    rate = float(-slope[0])
    rate_error = math.sqrt(cov[0, 0]) * _correlation_inflation(recent - np.polyval(slope, recent_t))
    elapsed = t - t[0]
    now = float(elapsed[-1])
    start = max(float(history[0]), 1e-9)
    (amplitude, tau), (_, tau_error) = _fit(_decay, elapsed, history, (start, max(now, 1.0)))
    (final, _, _), (final_error, _, _) = _fit(_free_decay, elapsed, history,
                                              (float(history[-1]), start, max(now, 1.0) / 2))
    if abs(gap) <= threshold:
        outlook, at_rate, to_agree = AGREED, 0.0, 0.0
    elif gap < 0:  # crossed: |G| closes at −d|G|/dt = +dG/dt (module docstring)
        rate = -rate
        at_rate = (abs(gap) - threshold) / rate if rate > 0 else math.inf
        outlook, to_agree = CROSSED, at_rate
        tau = tau_error = final = final_error = math.nan
    elif rate < -LEVEL_OFF_SIGMAS * rate_error or not (tau > 0 and amplitude > 0):
        outlook, at_rate, to_agree = NOT_CLOSING, math.inf, math.inf
    else:
        at_rate = (gap - threshold) / rate if rate > 0 else math.inf
        to_agree = max(0.0, tau * math.log(amplitude / threshold) - now)
        outlook = (LEVELLING_OFF if final == final and final_error == final_error
                   and final - LEVEL_OFF_SIGMAS * final_error > threshold else CLOSING)
    return BracketForecast(
        time=float(t[-1]), segments=len(t), upper=upper, gap=gap, gap_error=gap_error,
        noise_floor=tuple(floors), inefficiency=float(g), threshold=threshold,
        closing_rate=rate, closing_rate_error=rate_error, time_at_present_rate=float(at_rate),
        relaxation_time=float(tau), relaxation_time_error=float(tau_error),
        time_to_agree=float(to_agree), free_asymptote=float(final),
        free_asymptote_error=float(final_error), outlook=outlook)


def _common_decay(t2, final, amplitude_a, amplitude_b, tau):
    """r_a then r_b (``t2``: the times twice over) relaxing to one ``final`` with one τ."""
    half = len(t2) // 2
    return np.concatenate([final + _decay(t2[:half], amplitude_a, tau),
                           final + _decay(t2[half:], amplitude_b, tau)])


def common_steady_state(times, series_a, series_b, since: float) -> dict:
    """The steady value S that two starts approach from either side, r_k(t) = S + A_k e^{−t/τ}
    with one S and one τ (the bracket's premise), fitted to both histories from ``since`` on;
    its error widened by the residuals' correlation.  Each start relaxes monotonically, so
    the starts' last values bound S whatever the fit (``bounds``: the means over their last
    ``window`` = 6 segments); S outside them, or a fit that fails, is reported as is with
    ``within_bounds`` False.  A single τ is a model: the later the fit starts, the less a
    faster early mode pulls S toward the start that moved most (state both in a record)."""
    t = np.asarray(times, dtype=float)
    a, b = np.asarray(series_a, dtype=float), np.asarray(series_b, dtype=float)
    if not (len(t) == len(a) == len(b)):
        raise ValueError(f"the histories differ in length: {len(t)}, {len(a)}, {len(b)}")
    keep = t >= since
    if keep.sum() < 8:
        raise ValueError(f"a common fit needs at least 8 segments after t = {since:g}, "
                         f"got {int(keep.sum())}")
    t0 = t[keep][0]
    elapsed = t[keep] - t0
    tt, yy = np.concatenate([elapsed, elapsed]), np.concatenate([a[keep], b[keep]])
    guess = (0.5 * (a[-1] + b[-1]), a[keep][0] - a[-1], b[keep][0] - b[-1],
             max(float(elapsed[-1]), 1.0) / 2)
    p, error = _fit(_common_decay, tt, yy, guess)
    bounds = sorted(float(np.mean(x[-6:])) for x in (a, b))
    final = float(p[0])
    return {"steady": final, "steady_error": float(error[0]), "relaxation_time": float(p[3]),
            "relaxation_time_error": float(error[3]), "since": float(since),
            "bounds": bounds, "within_bounds": bool(bounds[0] <= final <= bounds[1])}


def dataset_forecast(ds) -> BracketForecast | None:
    """The forecast of a bracketed mixture's fields (its ``bracket_*`` variables and
    attributes, :func:`analysis.dem.bracket.bracket_dataset`); None for any other case."""
    if ds.attrs.get("certification") != "bracket" or "bracket_separation" not in ds:
        return None
    separation = np.asarray(ds["bracket_separation"].values, dtype=float)
    keep = np.all(np.isfinite(separation), axis=0)
    window = int(ds.attrs.get("bracket_window", 6))
    if keep.sum() < max(window, 4):
        return None
    return forecast(ds["bracket_segment_time"].values[keep], separation[0, keep],
                    separation[1, keep], window,
                    float(ds.attrs["bracket_separation_precision"]))
