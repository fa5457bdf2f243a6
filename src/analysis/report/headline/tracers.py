"""Headline rows of the tracer study (§4.1, figs 4-5): c, its trend with φ, Re, the
linearity of eq. 3.28 and the recording window."""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

from analysis.core import paper
from analysis.core.formatting import is_finite_number, plus_minus
from analysis.fits.regression import weighted_mean
from analysis.report.headline.common import (
    AGREE,
    DISAGREE,
    INSUFFICIENT,
    _row,
    sign_verdict,
    verdict,
)


def drag_rows(coefficients: dict, drag: xr.Dataset | None) -> list[dict]:
    section = "section 4.1, figs 4-5"
    c_ref, re_ref = paper.DRAG_COEFFICIENT, paper.MAX_REYNOLDS_NUMBER
    c_paper = f"≈ {c_ref.value:g} (Newtonian value)"
    if drag is None and coefficients.get("c_from") and coefficients.get("c"):
        return [_row("c used by T_E and the predictor", c_paper, coefficients["c_model"], "information",
                     f"from {coefficients['c_from']}, the tracer study of another scene: its rows (c per θ, "
                     "the trend, the linearity, Re) are in that scene's headline", section, "c/used")]
    if drag is None:
        return [
            _row("c (Stokes drag coefficient)", c_paper, f"configured c = {coefficients['c_configured']:g}",
                 INSUFFICIENT, coefficients["c_source"], section, "c"),
            _row("trend of c with φ", "c decreases with φ", "not measured", INSUFFICIENT,
                 "scene has no tracer study", section, "c/trend"),
            _row("max Re = ρ_m v/η", f"{re_ref.value:g}", "not measured", INSUFFICIENT,
                 "scene has no tracer study", section, "reynolds_number/max"),
        ]
    rows = []
    c_points = [p for p in coefficients["c"] if p["c"] is not None]
    for p in coefficients["c"]:
        rows.append(_row(f"c at θ = {p['theta_deg']:g}° (φ = {p['packing_fraction'] or float('nan'):.3f})",
                         c_paper, plus_minus(p["c"], p["c_stderr"]),
                         verdict(p["c"], p["c_stderr"], c_ref.value, c_ref.uncertainty),
                         "; ".join(x for x in (p.get("note", ""), p.get("design_note", ""),
                                               f"{p['n_cases']:.0f} tracer case(s), "
                                               f"{p.get('n_tracers') or 0:.0f} tracers; error: "
                                               + coefficients.get("c_error_method", "")) if x), section,
                         f"c/theta{p['theta_deg']:g}"))
    if len(c_points) >= 2:
        pooled, pooled_err = weighted_mean([p["c"] for p in c_points],
                                           [p["c_stderr"] if p["c_stderr"] is not None else np.nan for p in c_points])
        rows.append(_row("c, weighted mean over θ", c_paper, plus_minus(pooled, pooled_err),
                         verdict(pooled, pooled_err, c_ref.value, c_ref.uncertainty), "", section, "c/mean"))
    rows.extend(linearity_rows(coefficients))
    fit = coefficients.get("c_of_phi")
    if fit:
        rows.append(_row("trend of c with φ: slope dc/dφ", "negative (c decreases with φ)",
                         plus_minus(fit["slope"], fit["slope_stderr"], 2) + _interval_text(fit),
                         sign_verdict(fit["slope"], fit["slope_stderr"], int(paper.DRAG_COEFFICIENT_TREND.value)),
                         f"c(φ) = {fit['intercept']:.3g} + ({fit['slope']:.3g}) φ over {fit['n_points']} inclinations"
                         + _resolution_text(fit), section, "c/trend"))
    else:
        rows.append(_row("trend of c with φ: slope dc/dφ", "negative (c decreases with φ)",
                         "not measurable", INSUFFICIENT,
                         f"c fitted at {len(c_points)} inclination(s); a trend needs two or more", section,
                         "c/trend"))
    used = drag["used"].values == 1
    re = drag["reynolds_number"].values
    if used.any() and np.isfinite(re[used]).any():
        i = int(np.nanargmax(np.where(used, re, -np.inf)))
        v, ve = drag["sinking_velocity"].values[i], drag["sinking_velocity_stderr"].values[i]
        re_err = abs(re[i] * ve / v) if is_finite_number(ve) and v != 0 else math.nan
        thetas = drag["theta_deg"].values[used]
        masses = drag["mass_ratio"].values[used]
        paper_masses, paper_thetas = paper.TRACER_MASS_RATIOS.value, paper.TRACER_INCLINATIONS.value
        comparable = (masses.max() >= paper_masses[1]
                      and thetas.min() <= paper_thetas[0] and thetas.max() >= paper_thetas[1])
        if comparable:
            rows.append(_row("max Re = ρ_m v/η", f"{re_ref.value:g}", plus_minus(re[i], re_err),
                             verdict(re[i], re_err, re_ref.value, re_ref.uncertainty),
                             f"at {drag['tracer_case'].values[i]}", section, "reynolds_number/max"))
        else:
            ok = is_finite_number(re_err)
            rows.append(_row("max Re = ρ_m v/η", f"{re_ref.value:g} (claim: Re ≪ 1)",
                             plus_minus(re[i], re_err),
                             (AGREE if re[i] + 2 * re_err < 1 else DISAGREE) if ok else INSUFFICIENT,
                             f"at {drag['tracer_case'].values[i]}; value not comparable with {re_ref.value:g} "
                             f"(scene's tracers: m_H ≤ {masses.max():g}, θ = "
                             + (f"{thetas.min():g}" if thetas.min() == thetas.max() else f"{thetas.min():g}-{thetas.max():g}")
                             + "°; "
                             f"paper m_H ≤ {paper_masses[1]:g}, θ = {paper_thetas[0]:g}-{paper_thetas[1]:g}°): "
                             "tested Re < 1", section, "reynolds_number/max"))
    else:
        rows.append(_row("max Re = ρ_m v/η", f"{re_ref.value:g}", "no usable tracer case",
                         INSUFFICIENT, "", section, "reynolds_number/max"))
    rows.extend(window_rows(coefficients))
    return rows


def _interval_text(fit: dict) -> str:
    interval = fit.get("slope_interval_2sigma")
    if not interval or not all(is_finite_number(v) for v in interval):
        return ""
    return f" (2σ interval {interval[0]:.3g} to {interval[1]:.3g})"


def _resolution_text(fit: dict) -> str:
    """What the tracers used can resolve, and how many would resolve the measured slope."""
    n, resolvable, needed = (fit.get(k) for k in ("tracers_per_inclination", "resolvable_slope", "tracers_needed"))
    if not (is_finite_number(n) and is_finite_number(resolvable)):
        return ""
    text = f"; with {n:.0f} tracers per inclination a slope is resolved at 2σ beyond |dc/dφ| = {resolvable:.3g}"
    if needed is not None:
        text += (f"; the measured slope would lie 2σ from zero with about {needed:.0f} tracers per inclination"
                 " (errors scaled as 1/√n from the measured scatter)")
    return text


def linearity_rows(coefficients: dict) -> list[dict]:
    """One row per inclination with three or more tracer masses: the intercept of the free
    fit ηv = k (m_H − 1) cosθ + a, zero within 2σ for the line through the origin of (3.28)."""
    rows = []
    for p in coefficients.get("c") or []:
        verdict_text = p.get("linearity") or ""
        if not verdict_text:
            continue
        a, a_err = p["free_fit_intercept"], p["free_fit_intercept_stderr"]
        rows.append(_row(f"linearity at θ = {p['theta_deg']:g}°: intercept a of ηv = k (m_H − 1) cosθ + a",
                         "0 (fig 4: linear through the origin, eq. 3.28)", plus_minus(a, a_err, 4),
                         AGREE if verdict_text == "linear" else DISAGREE,
                         f"{verdict_text}: |a| {'within' if verdict_text == 'linear' else 'beyond'} 2σ of zero "
                         f"({p.get('n_masses') or 0:.0f} masses, {p['n_cases']:.0f} tracer cases; error: "
                         + coefficients.get("c_error_method", "") + ")",
                         "section 4.1, fig 4", f"c/linearity/theta{p['theta_deg']:g}"))
    return rows


def window_rows(coefficients: dict) -> list[dict]:
    """ηv over a doubled recording window against the paper's (§2: 2 (d/g)^½ after 2
    discarded), one row per window-check case."""
    rows = []
    for w in coefficients.get("window_checks") or []:
        rows.append(_row(
            f"ηv recorded over {w['window_record_time']:.3g} instead of {w['window_reference_record_time']:.3g} "
            f"(d/g)^½, θ = {w['window_theta_deg']:g}°",
            "unchanged (the paper records 2 (d/g)^½, §2)",
            f"{plus_minus(w['window_eta_v'], w['window_eta_v_stderr'], 4)} against "
            f"{plus_minus(w['window_reference_eta_v'], w['window_reference_eta_v_stderr'], 4)}",
            AGREE if w["window_verdict"] == "unchanged" else DISAGREE if w["window_verdict"] == "changed"
            else INSUFFICIENT,
            f"{w['window_verdict'] or 'no error'}: difference "
            f"{plus_minus(w['window_difference'], w['window_difference_stderr'], 4)} "
            f"({w['window_check']} against {w['window_reference_case']}; the two cases' run scatters "
            "combined as independent)", "section 2, section 4.1", f"c/window/{w['window_check']}"))
    return rows
