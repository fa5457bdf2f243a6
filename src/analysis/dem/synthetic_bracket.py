"""Synthetic brackets with a known steady state: how often a certificate holds (issue 34).

A bracket's certificate (:func:`analysis.dem.bracket.decide`) is a claim about the steady
state; this module measures how often the claim is true.  Each synthetic bracket is built
like the recorded H = 25 ones:

* two starts approach a known steady separation Δy* from opposite sides, each as
  Δy_i(t) = Δy* + A_i e^(−t/τ_i) (t at the end of each segment of ``segment_time``);
* the heavy-fraction profile over the bulk bins is a logistic f(y) = 1/(1 + e^((y − ȳ)/w))
  in a uniform layer of height 2ȳ whose width w(t) gives that Δy(t) (so f and Δy relax
  together, f* the profile of Δy*);
* correlated noise on every segment: an AR(1) series of stationary standard deviation
  ``separation_noise`` on Δy and ``profile_noise`` on f in each bin, with the
  autocorrelation a = (g − 1)/(g + 1) of a statistical inefficiency g;
* the mean height ȳ carries no noise (Δy/ȳ is then Δy scaled).

The stopping rule is applied after every segment exactly as the driver does
(:func:`analysis.dem.bracket.decide`: the first test, the test window, the straddle test,
both certifying branches, ``converged`` included); the starts' own drift tests are not
simulated (they only label a bracket that ends uncertified).

The certificate's promise, stated as margins: |Δy* − (m_a + m_b)/2| ≤ δ =
:data:`SEPARATION_MARGIN` (m_a, m_b the two window means of Δy) and the RMS over the bulk of
the certified f(y) (the mean of the two window profiles) minus f* ≤ :data:`PROFILE_MARGIN`.
The interval [min_i(m_i − 2 e_i), max_i(m_i + 2 e_i)] (:func:`certified_interval`, e_i the
window errors inflated by √g) is measured too: it is not a valid promise where one start
begins near the steady state (docs/benchmarks.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from analysis.dem.bracket import decide
from analysis.fields import steady_state

#: half-width of the certified interval about each start's window mean, in its errors
INTERVAL_ERRORS = 2.0
#: the certificate's promise (measured by benchmarks/bracket_coverage.py): the steady Δy
#: lies within SEPARATION_MARGIN (d) of the certified value (the mean of the two window
#: means), and the certified f(y) (the mean of the two window profiles) within
#: PROFILE_MARGIN (RMS over the bulk) of the steady f(y)
SEPARATION_MARGIN = 0.1
PROFILE_MARGIN = 0.02


def certified_interval(separation, separation_error,
                       errors: float = INTERVAL_ERRORS) -> tuple[float, float]:
    """The interval a certificate promises holds the steady Δy:
    [min_i(m_i − errors·e_i), max_i(m_i + errors·e_i)] over the two starts' window means."""
    m = np.asarray(separation, dtype=float)
    e = np.asarray(separation_error, dtype=float)
    return float(np.min(m - errors * e)), float(np.max(m + errors * e))


@dataclass
class SyntheticBracket:
    """The parameters of a family of synthetic brackets (lengths in d, times in (d/g)^½).

    The defaults are the canonical H = 25 mixture's (reference_mixtures, 25°/3/0.5):
    Δy* ≈ 12.45 d, ȳ = 13.09 d, τ ≈ 750 and 1000 (d/g)^½ (fits of its two starts),
    σ(Δy) = 0.03 d and σ(f) = 0.02 per segment of 10 (d/g)^½, g = 9 (8.1–10.8 measured),
    24 bulk bins; ``offsets`` are the targeted starts' ±1 % of Δy/ȳ."""

    steady_separation: float = 12.45
    mean_height: float = 13.09
    offsets: tuple = (0.125, -0.125)
    relaxation_times: tuple = (750.0, 1000.0)
    segment_time: float = 10.0
    separation_noise: float = 0.03
    profile_noise: float = 0.02
    inefficiency: float = 9.0
    n_bulk: int = 24
    bulk_exclusion: float = 3.0

    def heights(self) -> np.ndarray:
        top = 2.0 * self.mean_height
        return np.linspace(self.bulk_exclusion, top - self.bulk_exclusion, self.n_bulk)

    def profile(self, separation: np.ndarray) -> np.ndarray:
        """f(y) over the bulk bins of the logistic profile(s) of Δy = ``separation``."""
        widths = np.interp(separation, *self._width_table())
        y = self.heights()
        z = (y[None, :] - self.mean_height) / np.asarray(widths, dtype=float)[:, None]
        return 1.0 / (1.0 + np.exp(np.clip(z, -50, 50)))

    def _width_table(self):
        """(Δy, w) of the logistic profile in a uniform layer of height 2ȳ, Δy increasing."""
        if not hasattr(self, "_table"):
            y = np.linspace(0.0, 2.0 * self.mean_height, 2001)
            widths = np.geomspace(0.02, 40.0, 600)[::-1]
            separations = []
            for w in widths:
                f = 1.0 / (1.0 + np.exp(np.clip((y - self.mean_height) / w, -50, 50)))
                separations.append(np.sum(y * (1 - f)) / np.sum(1 - f) - np.sum(y * f) / np.sum(f))
            self._table = (np.array(separations), widths)
        return self._table


def ar1_noise(rng: np.random.Generator, n: int, sigma: float, inefficiency: float,
              shape: tuple = ()) -> np.ndarray:
    """AR(1) noise of ``n`` segments (axis 0), stationary standard deviation ``sigma``,
    statistical inefficiency g = (1 + a)/(1 − a)."""
    a = (inefficiency - 1.0) / (inefficiency + 1.0)
    out = np.empty((n, *shape))
    out[0] = rng.normal(0.0, sigma, shape)
    innovation = sigma * math.sqrt(1.0 - a * a)
    for k in range(1, n):
        out[k] = a * out[k - 1] + rng.normal(0.0, innovation, shape)
    return out


def histories(model: SyntheticBracket, n_segments: int, rng: np.random.Generator) -> list[dict]:
    """The two starts' recorded histories (``separations``, ``profiles``, ``heights``)."""
    t = model.segment_time * np.arange(1, n_segments + 1)
    out = []
    for offset, tau in zip(model.offsets, model.relaxation_times):
        clean = model.steady_separation + offset * np.exp(-t / tau)
        separations = clean + ar1_noise(rng, n_segments, model.separation_noise,
                                        model.inefficiency)
        profiles = model.profile(clean) + ar1_noise(rng, n_segments, model.profile_noise,
                                                    model.inefficiency, (model.n_bulk,))
        out.append({"separations": separations, "profiles": profiles,
                    "heights": np.full(n_segments, model.mean_height)})
    return out


@dataclass
class Outcome:
    """One synthetic bracket under the rule: its verdict, when, and whether it holds."""

    status: str
    segments: int
    time: float
    separation: tuple = (math.nan, math.nan)
    separation_error: tuple = (math.nan, math.nan)
    interval: tuple = (math.nan, math.nan)
    covered: bool = False
    midpoint_miss: float = math.nan
    profile_miss: float = math.nan
    missing_start: str = "not tested"
    details: dict = field(default_factory=dict)


def first_verdict(starts: list[dict], protocol: dict, bracket: dict, bulk: np.ndarray,
                  max_segments: int | None = None) -> tuple[int, str, dict]:
    """Apply :func:`analysis.dem.bracket.decide` after every segment of two recorded (or
    synthetic) histories, as the driver does: (segments, status, details) of the first
    verdict that is not ``evolving``; the last segment (``max_segments``, by default the
    histories' length) is final, and a pair still uncertified there ends ``not_converged``
    (the starts' own drift tests, which would label it, are not replayed)."""
    n_all = min(len(s["separations"]) for s in starts)
    last = n_all if max_segments is None else min(max_segments, n_all)
    for n in range(1, last + 1):
        reports = [{"separations": list(s["separations"][:n]), "profiles": s["profiles"][:n],
                    "heights": list(s["heights"][:n]), "bulk": bulk,
                    "own_status": steady_state.NOT_CONVERGED if n == last else
                    steady_state.EVOLVING, "final": n == last} for s in starts]
        status, details = decide(reports, protocol, bracket)
        if status != steady_state.EVOLVING:
            return n, status, details
    raise ValueError("no segment to decide on")


def run_rule(model: SyntheticBracket, protocol: dict, bracket: dict, max_segments: int,
             rng: np.random.Generator) -> Outcome:
    """One synthetic bracket under the rule (:func:`first_verdict`), scored against its
    known steady state."""
    starts = histories(model, max_segments, rng)
    truth_profile = model.profile(np.array([model.steady_separation]))[0]
    n, status, details = first_verdict(starts, protocol, bracket,
                                       np.ones(model.n_bulk, dtype=bool))
    outcome = Outcome(status, n, n * model.segment_time,
                      missing_start=str(details.get("bracket_missing_start", "not tested")),
                      details=details)
    if status == steady_state.STEADY:
        m = tuple(details["bracket_separation"])
        e = tuple(details["bracket_separation_error"])
        low, high = certified_interval(m, e)
        window = int(details["bracket_window"])
        mean_profile = 0.5 * (np.mean(starts[0]["profiles"][n - window:n], axis=0)
                              + np.mean(starts[1]["profiles"][n - window:n], axis=0))
        outcome.separation, outcome.separation_error = m, e
        outcome.interval = (low, high)
        outcome.covered = bool(low <= model.steady_separation <= high)
        outcome.midpoint_miss = float(0.5 * (m[0] + m[1]) - model.steady_separation)
        outcome.profile_miss = float(np.sqrt(np.mean((mean_profile - truth_profile) ** 2)))
    return outcome


def coverage(outcomes: list[Outcome], margins=(0.05, 0.1)) -> dict:
    """Fractions of certified brackets whose promise holds (the interval; each margin δ on
    the midpoint), the fraction certified, and the stopping times (quantiles)."""
    certified = [o for o in outcomes if o.status == steady_state.STEADY]
    times = np.array([o.time for o in certified])
    result = {"brackets": len(outcomes), "certified": len(certified),
              "certified_fraction": len(certified) / max(len(outcomes), 1)}
    if certified:
        misses = np.abs([o.midpoint_miss for o in certified])
        result["interval_coverage"] = float(np.mean([o.covered for o in certified]))
        for delta in margins:
            result[f"margin_{delta:g}_coverage"] = float(np.mean(misses <= delta))
        result["time_quantiles"] = {q: float(np.quantile(times, q))
                                    for q in (0.05, 0.25, 0.5, 0.75, 0.95)}
        profile_misses = np.array([o.profile_miss for o in certified])
        result["profile_miss_median"] = float(np.median(profile_misses))
        result[f"profile_margin_{PROFILE_MARGIN:g}_coverage"] = float(
            np.mean(profile_misses <= PROFILE_MARGIN))
        result["promise_coverage"] = float(np.mean(
            (misses <= SEPARATION_MARGIN) & (profile_misses <= PROFILE_MARGIN)))
    return result
