"""The expected time to the verdict of a bracketed mixture, from the mixtures certified with
the same protocol, scaled by the bulk shear rate (issue 35, point 4).

A bracket's starts relax towards the steady segregated state with a time τ set by the
diffusive mixing across the layer, D = b γ̇ d² (eq. 3.32): τ ∝ H² / (b γ̇ d²), so at one
layer height a mixture needs about the same *strain* γ̇ t to its verdict at every
inclination.  The expected equilibration of a pending mixture at θ is therefore

    t_expected(θ) = median_i [ t_i γ̇(θ_i) ] / γ̇(θ),

over the certified mixtures i that ran with the same starts and stopping rule (their
``equilibration_time`` to the verdict, from their fields files), with γ̇(θ) the bulk shear
rate of the published base flows (``reference/base``, H = 20, linear in θ between them;
a mixture's bulk shear rate at H = 25 is larger by about (25/20)^½ at every θ, which
cancels in the ratio).

The strain is not the same at every mass ratio: the m_H 3 brackets certified at strains
284–332, m_H 2 at 928, and m_H 1.5 ran to its cap (strain 1280) without a verdict (its Δy/ȳ
wanders slowly; docs/benchmarks.md).  So the median is taken over the certified mixtures of
the pending one's own m_H where the protocol has any (with those of that m_H that ran to
their longest equilibration without a verdict, each a lower bound on its strain to a
verdict: right-censored, so the median is Kaplan–Meier's, :func:`censored_median`, which a
bound below it cannot pull down); where it has none certified at that m_H but one that ran to its cap, that one's
strain is a lower bound and the expectation is the bound (at least) where it exceeds the
median over every m_H; otherwise that median.  The
composition is not scaled (f_T 0.25 and 0.75 certified at m_H 3's strains).  A θ outside
the base flows' range, or no certified mixture of the protocol, gives no expectation (the
caller then uses the upper bound).
"""

from __future__ import annotations

import functools
import math
import statistics
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import xarray as xr

from analysis.dem.targeted import repository_path
from analysis.fields.bulk_region import bulk_mask
from analysis.fields.steady_state import STEADY

#: the published base flows whose bulk shear rate scales the expectation (reference scene)
SHEAR_RATE_FLOWS = "reference/base"
#: bins within this distance (d) of the base and of the free surface are not bulk (paper ~3 d)
BULK_EXCLUSION = 3.0


@dataclass(frozen=True)
class Expectation:
    """The expected equilibration time (d/g)^½ of a pending bracket and where it comes from."""

    time: float
    source: str


@functools.lru_cache(maxsize=4)
def bulk_shear_rates(folder=SHEAR_RATE_FLOWS, friction: float = 0.5) -> dict[float, float]:
    """{θ: mean bulk shear rate} of the base flows (fields files) under ``folder`` (read
    once per process; do not modify the returned dict)."""
    rates = {}
    for path in sorted(repository_path(folder).glob("*/fields.nc")):
        with xr.open_dataset(path) as ds:
            if not math.isclose(float(ds.attrs.get("friction", friction)), friction):
                continue
            mask = bulk_mask(ds, BULK_EXCLUSION)
            rates[float(ds.attrs["theta_deg"])] = float(np.nanmean(ds["shear_rate"].values[mask]))
    return rates


def shear_rate_at(theta_deg: float, rates: dict[float, float]) -> float | None:
    """γ̇ at ``theta_deg``, linear between the measured inclinations (None outside them)."""
    thetas = sorted(rates)
    if not thetas or not thetas[0] <= theta_deg <= thetas[-1]:
        return None
    return float(np.interp(theta_deg, thetas, [rates[t] for t in thetas]))


def protocol_key(bracket: dict) -> tuple[str, str]:
    """What makes two brackets comparable: their starts and their stopping rule."""
    return (", ".join(bracket.get("starts", [])), bracket.get("rule", "sign"))


@dataclass(frozen=True)
class FinishedBracket:
    """A finished bracketed mixture of a protocol: its fields file, θ, m_H, equilibration
    time (to the verdict, or to the cap), whether it certified and whether it ran to its
    longest equilibration."""

    path: str
    theta_deg: float
    mass_ratio: float
    time: float
    certified: bool
    capped: bool


def protocol_brackets(folders, key: tuple[str, str]) -> list[FinishedBracket]:
    """Every finished bracketed mixture run with ``key`` (:func:`protocol_key`) whose fields
    file lies under ``folders`` (searched recursively: published mixtures and kept
    measurements alike), each file once."""
    found, seen, runs = [], set(), set()
    for folder in folders:
        root = repository_path(folder)
        if not root.is_dir():
            continue
        for path in sorted(root.glob("**/mixture/*/fields.nc")):
            real = path.resolve()
            if real in seen:
                continue
            seen.add(real)
            with xr.open_dataset(path) as ds:
                # an adopted mixture is a copy of its published file: one run, counted once
                run = (path.parent.name, ds.attrs.get("equilibration_time"),
                       ds.attrs.get("steady_state_status"))
                if run in runs:
                    continue
                runs.add(run)
                a = ds.attrs
                if (a.get("certification") != "bracket"
                        or (a.get("bracket_starts"), a.get("bracket_rule", "sign")) != key):
                    continue
                time = float(a.get("equilibration_time", math.nan))
                if not math.isfinite(time):
                    continue
                cap = float(a.get("protocol_max_equilibration_time", math.inf))
                segment = float(a.get("protocol_segment_time", a.get("equilibration_segment_time", 0.0)))
                found.append(FinishedBracket(
                    str(path), float(a["theta_deg"]), float(a.get("mass_ratio", math.nan)), time,
                    a.get("steady_state_status") == STEADY, time >= cap - max(segment, 1e-9)))
    return found


def certified_brackets(folders, key: tuple[str, str]) -> list[tuple[str, float, float]]:
    """(file, θ, equilibration time to the verdict) of every certified bracketed mixture
    of :func:`protocol_brackets`."""
    return [(b.path, b.theta_deg, b.time) for b in protocol_brackets(folders, key) if b.certified]


def expected_equilibration(config: dict, folders, rates: dict[float, float]) -> Expectation | None:
    """The expected equilibration of the bracketed mixture ``config`` (its case
    configuration) from the certified mixtures of its protocol under ``folders``; None
    without any, or where γ̇ is not known at its θ or theirs."""
    bracket = config.get("bracket") or {}
    theta = float(config["case"]["theta_deg"])
    mass_ratio = float(config["case"].get("mass_ratio", math.nan))
    own = shear_rate_at(theta, rates)
    if config.get("certification") != "bracket" or own is None:
        return None
    strains, same, capped = [], [], []
    for b in protocol_brackets(folders, protocol_key(bracket)):
        rate_i = shear_rate_at(b.theta_deg, rates)
        if rate_i is None:
            continue
        at_mass_ratio = math.isclose(b.mass_ratio, mass_ratio)
        if b.certified:
            strains.append(b.time * rate_i)
            if at_mass_ratio:
                same.append(b.time * rate_i)
        elif b.capped and at_mass_ratio:
            capped.append(b.time * rate_i)
    if not strains:
        return None
    where = f"over bulk shear rate {own:.3f} at {theta:g} deg"
    if same:  # a capped one is a lower bound on its strain (right-censored)
        median, at_least = censored_median(same, capped)
        bound = (f" and {len(capped)} that ran to the cap without a verdict (a lower bound "
                 "each; Kaplan-Meier median)" if capped else "")
        return Expectation(median / own,
                           f"{len(same)} certified mixture(s) of its protocol at m_H {mass_ratio:g}"
                           f"{bound}, median strain {'at least ' if at_least else ''}"
                           f"{median:.0f} {where}")
    median = statistics.median(strains)
    if capped and max(capped) > median:
        return Expectation(max(capped) / own,
                           f"no certified mixture of its protocol at m_H {mass_ratio:g}; one ran to "
                           f"its cap without a verdict at strain {max(capped):.0f} (the "
                           f"{len(strains)} certified mixture(s) of its protocol: median "
                           f"{median:.0f}): at least that, {where}")
    return Expectation(median / own, f"{len(strains)} certified mixture(s) of its protocol, median "
                                     f"strain {median:.0f} {where}")


def censored_median(exact, censored) -> tuple[float, bool]:
    """(median, whether it is only a lower bound) of the strains ``exact`` (to a verdict) and
    ``censored`` (lower bounds: runs ended without one), by Kaplan–Meier: the survival
    S(t) = Π_{t_j ≤ t} (1 − d_j / n_j) over the exact values t_j (d_j of them at t_j, n_j
    values ≥ t_j at risk, a bound at t_j counted at risk), the median the first t_j where
    S ≤ ½ (midway to the next exact value where S is ½ exactly, so that without bounds it is
    :func:`statistics.median`; at the last exact value, with bounds beyond it, that value as
    a lower bound).  Where S stays above ½ the median lies beyond every exact value: the
    largest value given, as a lower bound."""
    exact, censored = sorted(float(v) for v in exact), [float(v) for v in censored]
    if not exact and not censored:
        return math.nan, False
    values = sorted(set(exact))
    survival = 1.0
    for j, t in enumerate(values):
        at_risk = sum(v >= t for v in exact) + sum(c >= t for c in censored)
        survival *= 1.0 - exact.count(t) / at_risk
        if math.isclose(survival, 0.5, rel_tol=0.0, abs_tol=1e-12):
            if j + 1 < len(values):
                return 0.5 * (t + values[j + 1]), False
            # ½ at the last exact value: the median lies at or beyond it
            return t, any(c > t for c in censored)
        if survival < 0.5:
            return t, False
    return max(exact + censored), True


def search_folders(scene: dict, results: Path) -> list:
    """Where a scene's certified mixtures are: its results and its adopt_from folder."""
    folders = [Path(results)]
    if scene.get("adopt_from"):
        folders.append(scene["adopt_from"])
    return folders
