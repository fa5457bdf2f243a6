"""Headline table of the report: each number the paper states beside the measured value,
with a verdict.

The paper's numbers and their places are in :mod:`analysis.core.paper`; the rows compare:

* F_b/cosθ at the inclinations of table 3 (μp = 0.5) and the frictions of table 4 (θ = 25°),
  and the theory F_b/cosθ = 1 (eq. 3.25) at inclinations the tables do not list;
* c ≈ 3 and falling with φ (§4.1, fig 5), and the maximum Re = ρ_m v/η = 0.185 (§4.1);
* b = 0.041 of D = b γ̇ (§4.2, fig 12) and D_H = D_L (fig 8);
* the bulk φ at the ends of the scene's inclinations against 0.58 → 0.5 (§5);
* T_E/T_K of one to two orders of magnitude (§4.2, figs 9, 11);
* the slope of [f(1−f)]⁻¹ df/dy against 1/T_E over −(m_H − 1)cosθ, equal to 1 (eq. 3.29,
  figs 13–14);
* the predictor against the DEM f(y) (figs 15–17; the paper gives no number);
* per bracketed mixture, its steady state: "certified" once its two starts agreed, else
  "not certified" with how far apart they ended, their noise floor and the time they would
  need (:func:`certification_rows`, :mod:`analysis.fields.bracket_forecast`).

Verdicts.  "agree" when |measured − paper| ≤ 2 sqrt(σ_measured² + σ_paper²), "disagree"
otherwise, "insufficient data" when the scene cannot measure the number (not simulated, no
error estimate, too few points), "inconclusive" for a sign test whose 2σ interval contains
zero, "not certified" for a number measured on a mixture that ended ``steady_one_sided``
(its bracket's two starts did not agree by the longest equilibration: shown, with the verdict
it would have in the note, never counted as agreement).  σ_paper is the printed ± where the paper gives one, else half a unit of the last
printed digit (0.041 → 0.0005; :attr:`PaperValue.uncertainty`).  For φ at inclinations other
than 22° and 29° the reference is the paper's own rheology (table 2, eq. 3.34), with
σ_paper its disagreement with the paper's 0.50 at 29°.  Max Re is compared as a number only
when the scene's tracer sweep reaches the paper's (m_H = 20, θ = 22–29°); otherwise the
paper's claim Re < 1 is tested.

Only what the scene measures is shown: :func:`split_measured` moves every row without a
verdict (not simulated, no steady case, no tracer study, one inclination only, a case not
steady, …) out of the table into one list of {quantity, reason} ("left_out" of
headline.json), printed under the table as one line, "Not measured by this scene: …"
(:func:`not_measured_line`).

b (§4.2, fig 12): the headline b is the fit on the paper's own subset (θ = 25°, 50:50
mixtures of m_H 1.5–3, the cases that gave 0.041), the pooled fit (every steady mixture and
μp = 0.5 base flow) a separate row; each names the cases left out and why.

Definitions where the paper is ambiguous (stated in the notes):

* T_K (eq. 4.1) = ½ [f m_H u_H² + (1 − f) m_L u_L²] with u_s² the mean square of the *whole*
  fluctuation velocity vector (three components, about the local mean velocity), i.e. the
  fluctuation kinetic energy per particle: the paper calls u_H, u_L "the r.m.s. fluctuation
  velocities", which reads as the full vector.  The per-component (kinetic-theory)
  temperature would be 1/3 of u² and T_E/T_K three times larger.
* Re = ρ_m v/η with ρ_m = φ ρ_L, the effective medium's density at the tracer (§3.1).
* The predictor's no-slip plane against the DEM's y = 0: measured as the offset δ of
  :func:`analysis.comparison.steady.fit_velocity_offset` and shown in the comparison's note.

No plotting here: the rows are plain dicts (quantity, paper, measured, verdict, note,
section); :mod:`analysis.report.html` renders them.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import xarray as xr

from analysis.comparison.steady import disagreement_reason
from analysis.continuum import TABLE2, predict
from analysis.core import paper
from analysis.core.formatting import NO_ERROR_ESTIMATE, is_finite_number, plus_minus
from analysis.fields.bracket_forecast import dataset_forecast
from analysis.fields.bulk_region import bulk_mean_packing_fraction
from analysis.fields.finished_cases import AnalysisSettings, is_steady, steady_state_status
from analysis.fields.steady_state import ONE_SIDED, STEADY
from analysis.fits.regression import weighted_mean

#: the analysis settings (:class:`analysis.fields.finished_cases.AnalysisSettings`) that
#: headline_rows reads, its callees' included: what its rule passes
ANALYSIS_SETTINGS = ("bulk_exclusion", "surface_ratio")

AGREE, DISAGREE, INSUFFICIENT, INCONCLUSIVE = "agree", "disagree", "insufficient data", "inconclusive"
#: verdict of a number measured on a mixture that ended ``steady_one_sided`` (its bracket's two
#: starts did not agree by the longest equilibration): shown, with the verdict it would have
#: against the paper in its note, but not counted as agreement or disagreement
NOT_CERTIFIED = "not certified"
#: verdict of a bracketed mixture's steady state once its two starts agreed (its row in
#: :func:`certification_rows`); the other rows' verdicts compare with the paper
CERTIFIED = "certified"
NOT_SIMULATED = "not simulated"  # measured value of a row whose parameters the scene never ran
#: T_K as computed (eq. 4.1; see the module docstring), for the notes
GRANULAR_TEMPERATURE_DEFINITION = ("T_K = ½[f m_H u_H² + (1 − f) u_L²] (eq. 4.1) with u² the mean square of "
                                   "the full 3-component fluctuation velocity; per-component u² would make "
                                   "T_E/T_K 3 times larger")


def rheology_packing_fraction(theta_deg: float) -> float:
    """φ of the paper's rheology (table 2, eq. 3.34) at inclination θ: uniform in the model,
    so read off the closed-form prediction of a one-species layer."""
    prediction = predict(theta_deg, 1.0, 0.0, 1.0, rheology=TABLE2, n_points=2)
    return float(prediction.attrs["packing_fraction_value"])


def verdict(measured, measured_err, reference, reference_err, k: float = 2.0) -> str:
    """AGREE if |measured − reference| ≤ k sqrt(σ_measured² + σ_reference²), else DISAGREE;
    INSUFFICIENT without a finite measured value and error."""
    if not (is_finite_number(measured) and is_finite_number(measured_err)):
        return INSUFFICIENT
    sigma = math.hypot(float(measured_err), float(reference_err))
    return AGREE if abs(float(measured) - float(reference)) <= k * sigma else DISAGREE


def sign_verdict(value, err, expected_sign: int, k: float = 2.0) -> str:
    """AGREE if value has ``expected_sign`` by more than k σ, DISAGREE if the opposite sign by
    more than k σ, else INCONCLUSIVE; INSUFFICIENT without a finite value and error."""
    if not (is_finite_number(value) and is_finite_number(err)):
        return INSUFFICIENT
    if expected_sign * value - k * err > 0:
        return AGREE
    if expected_sign * value + k * err < 0:
        return DISAGREE
    return INCONCLUSIVE


def one_sided_note(would_be: str, case: str = "") -> str:
    """Note of a NOT_CERTIFIED row: why, and the verdict the value would have."""
    return (f"{case + ': ' if case else ''}{ONE_SIDED} (the bracket's two starts did not agree by the "
            f"longest equilibration; each start steady on its own): not certified; against the paper "
            f"the value would be '{would_be}'")


def _row(quantity, paper_text, measured, verdict_text, note="", section="", key=""):
    """One row of the headline table (the keys of headline.json).  ``key`` names the quantity
    independently of the scene's wording (``c/theta25`` for the c at 25° whatever the φ of
    the label), so that the rows of two scenes can be matched (:func:`beside_reference`)."""
    return {"quantity": quantity, "paper": paper_text, "measured": measured, "verdict": verdict_text,
            "note": note, "section": section, "key": key or quantity}


def buoyancy_rows(buoyancy: xr.Dataset | None) -> list[dict]:
    rows = []
    section = "tables 3-4, eq. 3.25"
    measured = {}
    if buoyancy is not None:
        for i in range(buoyancy.sizes["base_case"]):
            key = (float(buoyancy["theta_deg"].values[i]), float(buoyancy["friction"].values[i]))
            measured[key] = i

    def lookup(theta, mu):
        i = measured.get((theta, mu))
        if i is None:
            return None
        var = "buoyancy_total_over_cos_theta"
        return (float(buoyancy[var].values[i]), float(buoyancy[f"{var}_stderr"].values[i]),
                str(buoyancy["steady_state_status"].values[i]), i)

    mu_3, theta_4 = paper.FRICTION.value, paper.TABLE4_INCLINATION.value

    def paper_entry(theta, mu, part):
        """The paper's value of part ``part`` (index into PARTS) at (θ, μp), or None."""
        if mu == mu_3 and theta in paper.BUOYANCY_TABLE3:
            return paper.BUOYANCY_TABLE3[theta][part]
        if theta == theta_4 and mu in paper.BUOYANCY_TABLE4:
            return paper.BUOYANCY_TABLE4[mu][part]
        return None

    def key(part, theta, mu):
        return f"buoyancy_{part}/theta{theta:g}_mu{mu:g}"

    def compared(label, entry, hit, row_key):
        if hit is None:
            return _row(label, plus_minus(entry.value, entry.error, 2), NOT_SIMULATED, INSUFFICIENT,
                        "scene has no base case here", section, row_key)
        v, e, status, _ = hit
        return _row(label, plus_minus(entry.value, entry.error, 2), plus_minus(v, e),
                    verdict(v, e, entry.value, entry.uncertainty) if status == "steady" else INSUFFICIENT,
                    "" if status == "steady" else f"base flow {status}", section, row_key)

    for theta, (total, _, _) in sorted(paper.BUOYANCY_TABLE3.items()):
        rows.append(compared(f"F_b/cosθ at θ = {theta:g}°, μp = {mu_3:g}", total, lookup(theta, mu_3),
                             key("total", theta, mu_3)))
    for mu, (total, _, _) in sorted(paper.BUOYANCY_TABLE4.items()):
        if mu == mu_3:
            continue  # same entry as table 3 at 25°
        rows.append(compared(f"F_b/cosθ at θ = {theta_4:g}°, μp = {mu:g}", total, lookup(theta_4, mu),
                             key("total", theta_4, mu)))
    theory = paper.BUOYANCY_THEORY
    for (theta, mu), i in sorted(measured.items()):
        v, e, status, _ = lookup(theta, mu)
        if paper_entry(theta, mu, 0) is None:
            rows.append(_row(f"F_b/cosθ at θ = {theta:g}°, μp = {mu:g}", f"{theory.value:g} (theory, eq. 3.25)",
                             plus_minus(v, e),
                             verdict(v, e, theory.value, theory.uncertainty) if status == "steady" else INSUFFICIENT,
                             "inclination not in table 3: compared with the theory", section,
                             key("total", theta, mu)))
        var = "buoyancy_tangential_over_cos_theta"
        t, te = float(buoyancy[var].values[i]), float(buoyancy[f"{var}_stderr"].values[i])
        ref = paper_entry(theta, mu, 2)
        if ref is not None:
            rows.append(_row(f"F_t/cosθ at θ = {theta:g}°, μp = {mu:g} (tangential part)",
                             plus_minus(ref.value, ref.error, 2), plus_minus(t, te),
                             verdict(t, te, ref.value, ref.uncertainty) if status == "steady" else INSUFFICIENT,
                             "buoyancy from normal forces; tangential part negligible", section,
                             key("tangential", theta, mu)))
    return rows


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


def _one_sided_subset_left_out(attrs) -> str:
    """Note on the paper's-subset mixtures that ended ``steady_one_sided`` beside a certified
    subset: left out of its b, their own b given apart ("" without such a case)."""
    value = attrs.get("b_paper_subset_one_sided", math.nan)
    if not is_finite_number(value):
        return ""
    return (f"; left out: {attrs.get('b_paper_subset_one_sided_cases', '')} (steady_one_sided: not certified), "
            f"whose {attrs.get('b_paper_subset_one_sided_n_points', 0)} bulk bins alone give "
            f"{plus_minus(value, attrs.get('b_paper_subset_one_sided_stderr', math.nan), 4)}")


def diffusivity_rows(diffusivity: xr.Dataset | None) -> list[dict]:
    """b of D = b γ̇: the paper's subset (headline b; listed first when the scene has it) and
    the pooled fit; D_H/D_L.  Each note names the cases left out of the fit and why."""
    section = "section 4.2, figs 8, 12"
    b_ref, ratio_ref = paper.DIFFUSIVITY_SLOPE, paper.DIFFUSIVITY_SPECIES_RATIO
    if diffusivity is None:
        return [_row("b of D = b γ̇", f"{b_ref.value:g}", "not fitted", INSUFFICIENT,
                     "scene has no mixture study: the configured b is used", section, "b/paper_subset")]
    a = diffusivity.attrs
    excluded = a.get("excluded_cases", "")
    chi2 = lambda value: f"; fit χ²/ν = {value:.2g}" if is_finite_number(value) else ""  # noqa: E731
    subset_name = f"b of D = b γ̇, the paper's subset ({a.get('b_paper_subset_description', 'fig-12 cases')})"
    subset_b = a.get("b_paper_subset", math.nan)
    if is_finite_number(subset_b):
        subset = _row(subset_name, f"{b_ref.value:g}",
                      plus_minus(subset_b, a.get("b_paper_subset_stderr", math.nan), 4),
                      verdict(subset_b, a.get("b_paper_subset_stderr", math.nan), b_ref.value, b_ref.uncertainty),
                      f"headline b: the paper's 0.041 comes from these cases; {a.get('b_paper_subset_n_points', 0)} "
                      f"bulk bins of {a.get('b_paper_subset_cases', '')}; error: {a.get('b_error_method', '')}"
                      + chi2(a.get("b_paper_subset_chi2_reduced")) + _one_sided_subset_left_out(a),
                      section, "b/paper_subset")
    elif is_finite_number(a.get("b_paper_subset_one_sided", math.nan)):
        value, err = a["b_paper_subset_one_sided"], a.get("b_paper_subset_one_sided_stderr", math.nan)
        subset = _row(subset_name, f"{b_ref.value:g}", plus_minus(value, err, 4), NOT_CERTIFIED,
                      f"{a.get('b_paper_subset_one_sided_n_points', 0)} bulk bins of "
                      f"{a.get('b_paper_subset_one_sided_cases', '')}; "
                      + one_sided_note(verdict(value, err, b_ref.value, b_ref.uncertainty)), section,
                      "b/paper_subset")
    else:
        subset = _row(subset_name, f"{b_ref.value:g}", "no such case", INSUFFICIENT,
                      "the scene has no steady case of the paper's fig-12 kind"
                      + (f" (left out: {excluded})" if excluded else ""), section, "b/paper_subset")
    pooled = _row(f"b of D = b γ̇, pooled ({a.get('b_pooled_description', 'every steady case')})",
                  f"{b_ref.value:g}", plus_minus(a["b"], a["b_stderr"], 4),
                  verdict(a["b"], a["b_stderr"], b_ref.value, b_ref.uncertainty),
                  f"the paper's value is from its fig-12 subset; {a['b_n_points']} bulk bins; error: {a.get('b_error_method', '')}" + chi2(a["b_chi2_reduced"])
                  + (f"; left out: {excluded}" if excluded else ""), section, "b/pooled")
    rows = [subset, pooled] if subset["verdict"] != INSUFFICIENT else [pooled, subset]
    rows.append(_row("D_H / D_L (slope of D_H against D_L)",
                     f"{ratio_ref.value:g} (equal, except at the steepest θ)",
                     plus_minus(a["species_ratio"], a["species_ratio_stderr"]),
                     verdict(a["species_ratio"], a["species_ratio_stderr"], ratio_ref.value, ratio_ref.uncertainty),
                     f"{a['species_ratio_n_points']} bins holding both species"
                     + (f" ({a['species_ratio_bins_per_case']})" if a.get("species_ratio_bins_per_case") else ""),
                     section,
                     "diffusivity_species_ratio"))
    return rows


def packing_rows(fields, settings: AnalysisSettings) -> list[dict]:
    section = "section 5 (figs 3, 6)"
    by_theta = {}
    for ds in fields:
        if ds.attrs.get("study") in ("base", "mixture") and is_steady(ds):
            by_theta.setdefault(float(ds.attrs["theta_deg"]), []).append(bulk_mean_packing_fraction(ds, settings.bulk_exclusion, settings.surface_ratio))
    stated = paper.PACKING_FRACTION_RANGE
    low, high = min(stated), max(stated)
    paper_text = f"{stated[low].printed} (θ = {low:g}°) → {stated[high].printed} (θ = {high:g}°)"
    if not by_theta:
        return [_row("φ range over θ", paper_text, "no steady case", INSUFFICIENT, "", section,
                     "packing_fraction/range")]
    rheology_sigma = abs(rheology_packing_fraction(high) - stated[high].value)
    rows = []
    ends = sorted({min(by_theta), max(by_theta)})
    for theta in ends:
        values = np.array([v for v, _ in by_theta[theta]])
        errors = np.array([e for _, e in by_theta[theta]])
        phi = float(np.mean(values))
        err = float(np.sqrt(np.sum(errors**2)) / len(errors))
        if theta in stated:
            ref, ref_sigma = stated[theta].value, stated[theta].uncertainty
            paper_value = stated[theta].printed
            note = ""
        else:
            ref = rheology_packing_fraction(theta)
            ref_sigma = rheology_sigma
            paper_value = f"{ref:.3f} (table-2 rheology at {theta:g}°)"
            note = (f"paper states {paper_text}; at {theta:g}° the reference is the paper's "
                    f"rheology (eq. 3.34), ± {rheology_sigma:.3f} (its miss at {high:g}°)")
        which = "only" if len(ends) == 1 else ("lowest" if theta == ends[0] else "highest")
        rows.append(_row(f"bulk φ at θ = {theta:g}° ({which} θ of the scene)",
                         paper_value, plus_minus(phi, err), verdict(phi, err, ref, ref_sigma), note, section,
                         f"packing_fraction/theta{theta:g}"))
    if len(ends) == 1:
        rows.append(_row("φ range over θ", paper_text, "one inclination only", INSUFFICIENT, "", section,
                         "packing_fraction/range"))
    return rows


def one_sided_temperature_ratio(temperatures: xr.Dataset):
    """(median, min, max, bins) of T_E/T_K over the bulk bins of the ``steady_one_sided``
    mixtures, or None without such a bin."""
    one_sided = temperatures["steady_state_status"] == ONE_SIDED
    in_bulk = temperatures["in_bulk"].fillna(0) == 1
    ratio = temperatures["temperature_ratio"].where(in_bulk & one_sided & (temperatures["temperature_ratio"] > 0))
    values = ratio.values[np.isfinite(ratio.values)]
    if not values.size:
        return None
    return float(np.median(values)), float(values.min()), float(values.max()), int(values.size)


def temperature_rows(temperatures: xr.Dataset | None) -> list[dict]:
    section = "section 4.2, figs 9, 11"
    lo, hi = paper.TEMPERATURE_RATIO_RANGE.value
    if temperatures is None:
        return [_row("T_E / T_K", f"{lo:g}-{hi:g}", "no mixture study", INSUFFICIENT, "", section,
                     "temperature_ratio")]
    a = temperatures.attrs
    n = a["bulk_temperature_ratio_n_bins"]
    if not n:
        one_sided = one_sided_temperature_ratio(temperatures)
        if one_sided is not None:
            med, low, high, bins = one_sided
            would_be = AGREE if lo <= med <= hi else DISAGREE
            return [_row("T_E / T_K (median over bulk bins)", f"{lo:g}-{hi:g} (one to two orders of magnitude)",
                         f"{med:.3g} (range {low:.3g}-{high:.3g}, {bins} bins)", NOT_CERTIFIED,
                         f"{one_sided_note(would_be)}; c: {a.get('drag_coefficient_model', '')}; "
                         f"{GRANULAR_TEMPERATURE_DEFINITION}", section, "temperature_ratio")]
        flagged = [f"{c} ({st})" for c, st in zip(temperatures["case"].values,
                                                  temperatures["steady_state_status"].values)
                   if st != "steady"]
        return [_row("T_E / T_K", f"{lo:g}-{hi:g}", "no bulk bin of a steady mixture", INSUFFICIENT,
                     ("not steady: " + ", ".join(flagged) + " (profiles shown in figs 9, 11)") if flagged else "",
                     section, "temperature_ratio")]
    med = a["bulk_temperature_ratio_median"]
    return [_row("T_E / T_K (median over bulk bins)", f"{lo:g}-{hi:g} (one to two orders of magnitude)",
                 f"{med:.3g} (range {a['bulk_temperature_ratio_min']:.3g}-{a['bulk_temperature_ratio_max']:.3g}, {n} bins)",
                 AGREE if lo <= med <= hi else DISAGREE,
                 (f"median per steady case: {a['bulk_temperature_ratio_per_case']}; "
                  if a.get("bulk_temperature_ratio_per_case") else "")
                 + f"c: {a.get('drag_coefficient_model', '')}; {GRANULAR_TEMPERATURE_DEFINITION}", section,
                 "temperature_ratio")]


def segregation_rows(check: xr.Dataset | None) -> list[dict]:
    section = "eq. 3.29, figs 13-14"
    ref = paper.SEGREGATION_SLOPE_RATIO
    if check is None:
        return []
    rows = []
    for case in check["case"].values:
        r = check.sel(case=case)
        status = str(r["steady_state_status"].values)
        ratio, err = float(r["slope_ratio"]), float(r["slope_ratio_stderr"])
        note = f"{int(r['n_points'])} bins"
        if "slope_ratio_total_stderr" in r and is_finite_number(float(r["slope_ratio_total_stderr"])):
            err_statistical, drag = err, float(r["slope_ratio_drag_stderr"])
            err = float(r["slope_ratio_total_stderr"])
            note += (f"; error {err_statistical:.3f} statistical and {drag:.3f} from c (the slope "
                     "scales with c; jackknife over the tracer runs), in quadrature")
        text = plus_minus(ratio, err)
        v = verdict(ratio, err, ref.value, ref.uncertainty)
        if status == ONE_SIDED and v != INSUFFICIENT:
            v, note = NOT_CERTIFIED, f"{note}; {one_sided_note(v)}"
        elif status != "steady":
            v, note = INSUFFICIENT, f"{note}; case {status}"
        rows.append(_row(f"slope of [f(1-f)]⁻¹df/dy vs 1/T_E over -(m_H-1)cosθ, {case}",
                         f"{ref.value:g} (no fitted parameter)",
                         text, v, note, section, f"segregation_slope/{case}"))
    return rows


def comparison_rows(comparisons) -> list[dict]:
    section = "section 4.3, figs 15-17"
    rows = []
    for comp in comparisons:
        variables = list(comp["variable"].values)
        i = variables.index("heavy_fraction")
        rms, norm = float(comp["rms_difference"].values[i]), float(comp["rms_normalised_difference"].values[i])
        others = ", ".join(f"{v}: {comp['rms_difference'].values[j]:.3g}" for j, v in enumerate(variables)
                           if v != "heavy_fraction")
        status = comp.attrs.get("steady_state_status", "steady")
        if not is_finite_number(norm) or status not in ("steady", ONE_SIDED):
            v = INSUFFICIENT
        else:
            v = AGREE if norm <= 2.0 else DISAGREE
        certified = "" if status == "steady" else f"case {status}; "
        if status == ONE_SIDED and v != INSUFFICIENT:
            v, certified = NOT_CERTIFIED, one_sided_note(v) + "; "
        offset = ""
        if "velocity_offset" in comp:
            offset = (f"; no-slip plane of the model at δ = "
                      f"{plus_minus(float(comp['velocity_offset']), float(comp['velocity_offset_stderr']), 2)} d "
                      "above the DEM's y = 0 (best v_x(y − δ) over the bulk)")
        reason = (f"disagree because: {disagreement_reason(comp)}; " if v == DISAGREE
                  and "dem_heavy_centre_of_mass" in comp else "")
        rows.append(_row(f"predictor vs DEM f(y), {comp.attrs['case']}", "matches well (no number given)",
                         f"RMS {rms:.3g}, max {comp['max_abs_difference'].values[i]:.3g}, RMS/σ = {norm:.3g}",
                         v, certified + reason
                         + "agree = within 2σ on average (RMS/σ ≤ 2), σ² = σ_DEM² + σ_model²; "
                         + comp.attrs.get("band_note", "no model band") + "; "
                         + comp.attrs.get("drag_coefficient_packing_note", "") + offset
                         + f"; other RMS: {others}", section, f"prediction/{comp.attrs['case']}"))
        rows += _weight_coordinate_rows(comp, status, section)
        rows += _profile_rows(comp, status, section)
        rows += _centre_of_mass_rows(comp, status, section)
    return rows


def _weight_coordinate_rows(comp: xr.Dataset, status: str, section: str) -> list[dict]:
    """f of the predictor at the DEM's own weight fraction above each bin, M/M(0)
    (:func:`analysis.comparison.steady.predicted_on_dem_weight`): the DEM's φ(y) taken out."""
    if "rms_normalised_difference_on_dem_weight" not in comp:
        return []
    rms, norm = (float(comp[k]) for k in ("rms_difference_on_dem_weight", "rms_normalised_difference_on_dem_weight"))
    v, prefix = _certified(_rms_verdict(norm), status)
    model_y, model_err = (float(comp["predicted_heavy_centre_of_mass_on_dem_weight"]),
                          float(comp["predicted_heavy_centre_of_mass_on_dem_weight_stderr"]))
    dem_y, dem_err = float(comp["dem_heavy_centre_of_mass"]), float(comp["dem_heavy_centre_of_mass_stderr"])
    diff, err = model_y - dem_y, math.hypot(np.nan_to_num(dem_err), np.nan_to_num(model_err))
    return [_row(f"predictor vs DEM f at the DEM's weight above (its φ(y) taken out), {comp.attrs['case']}",
                 "— (not in the paper)",
                 f"RMS {rms:.3g}, RMS/σ = {norm:.3g}; heavy centre of mass {plus_minus(model_y, model_err, 3)} "
                 f"against {plus_minus(dem_y, dem_err, 3)} d (difference {plus_minus(diff, err, 3)})", v,
                 prefix + "the predicted f depends on the weight above only (eq. 4.2 with τ_xy = −sinθ M): "
                 "at the DEM's own M/M(0) of each bin, the DEM's φ(y) (looser near the base and the surface "
                 "than the model's uniform φ) no longer enters, and what differs is the segregation model "
                 "with its b and c; agree = RMS/σ ≤ 2, σ² = σ_DEM² + σ_model²", section,
                 f"prediction/on_dem_weight/{comp.attrs['case']}")]


def _rms_verdict(normalised_rms: float) -> str:
    """agree where a profile's RMS/σ over the bulk is ≤ 2, disagree above, insufficient
    without a number."""
    if not is_finite_number(normalised_rms):
        return INSUFFICIENT
    return AGREE if normalised_rms <= 2.0 else DISAGREE


def _certified(verdict_text: str, status: str) -> tuple[str, str]:
    """A verdict of a mixture row and the note's prefix, by the case's certification."""
    if verdict_text == INSUFFICIENT or status == "steady":
        return verdict_text, ""
    if status == ONE_SIDED:
        return NOT_CERTIFIED, one_sided_note(verdict_text) + "; "
    return INSUFFICIENT, f"case {status}; "


#: the flow profiles compared beside f(y) in the headline (figs 15-17 show them)
PROFILE_ROWS = {"velocity_x": "v_x(y)", "shear_rate": "γ̇(y)", "packing_fraction": "φ(y)"}


def _profile_rows(comp: xr.Dataset, status: str, section: str) -> list[dict]:
    """v_x, γ̇ and φ of the predictor against the DEM: RMS/σ over the bulk, agree ≤ 2."""
    rows = []
    variables = list(comp["variable"].values)
    for name, label in PROFILE_ROWS.items():
        if name not in variables:
            continue
        j = variables.index(name)
        rms, norm = float(comp["rms_difference"].values[j]), float(comp["rms_normalised_difference"].values[j])
        v, prefix = _certified(_rms_verdict(norm), status)
        units = str(comp["variable_units"].values[j]) if "variable_units" in comp else ""
        units = "" if units == "1" else units  # CF's unit of a dimensionless quantity
        rows.append(_row(f"predictor vs DEM {label}, {comp.attrs['case']}", "matches (figs 15-17)",
                         f"RMS {rms:.3g}{' ' + units if units else ''}, RMS/σ = {norm:.3g}", v,
                         prefix + "agree = RMS/σ ≤ 2 over the bulk, σ² = σ_DEM² + σ_model²", section,
                         f"prediction/{name}/{comp.attrs['case']}"))
    return rows


def _centre_of_mass_rows(comp: xr.Dataset, status: str, section: str) -> list[dict]:
    """The heavy particles' centre of mass of the predictor against the DEM's."""
    if "dem_heavy_centre_of_mass" not in comp:
        return []
    dem_y, dem_err = float(comp["dem_heavy_centre_of_mass"]), float(comp["dem_heavy_centre_of_mass_stderr"])
    model_y, model_err = (float(comp["predicted_heavy_centre_of_mass"]),
                          float(comp["predicted_heavy_centre_of_mass_stderr"]))
    diff, err = model_y - dem_y, math.hypot(dem_err, np.nan_to_num(model_err))
    v = (INSUFFICIENT if not (is_finite_number(diff) and is_finite_number(err) and err > 0)
         else AGREE if abs(diff) <= 2.0 * err else DISAGREE)
    v, prefix = _certified(v, status)
    reason = f"disagree because: {disagreement_reason(comp)}; " if v == DISAGREE else ""
    return [_row(f"heavy-particle centre of mass, predictor against DEM, {comp.attrs['case']}",
                 "matches (figs 15-17)",
                 f"{plus_minus(model_y, model_err, 3)} against {plus_minus(dem_y, dem_err, 3)} d "
                 f"(difference {plus_minus(diff, err, 3)})", v,
                 prefix + reason + "agree = within 2σ; the predictor's error is its band taken as fully "
                 "correlated over the bins", section, f"prediction/heavy_centre_of_mass/{comp.attrs['case']}")]


def error_against_run_time_rows(error_against_run_time: xr.Dataset | None) -> list[dict]:
    if error_against_run_time is None:
        return []
    a = error_against_run_time.attrs
    target = a["target_relative_error"]
    rows = []
    for name in ("b", "c"):
        if not a.get(f"{name}_prefixes_with_error"):
            continue
        need = a[f"{name}_wall_seconds_to_target"]
        rows.append(_row(f"wall time to {100 * target:g} % on {name}", "—",
                         f"{need:.3g} s (this run: {a[f'{name}_wall_seconds_run']:.3g} s, "
                         f"{100 * a[f'{name}_relative_error_final']:.2g} %)",
                         "information", f"σ ∝ t^-½ extrapolated from {a[f'{name}_prefixes_with_error']} "
                         f"prefix(es); includes {a[f'{name}_overhead_wall_seconds']:.3g} s of spin-up/equilibration",
                         "error against run time", f"wall_time_to_target/{name}"))
    return rows


def certification_rows(fields) -> list[dict]:
    """One row per bracketed mixture: certified (its two starts agreed), or not certified
    with how far apart its starts ended, their noise floor and the simulated time they would
    need (:mod:`analysis.fields.bracket_forecast`)."""
    rows = []
    for ds in fields:
        result = dataset_forecast(ds)
        if result is None:
            continue
        case, status = str(ds.attrs.get("case", "")), steady_state_status(ds)
        quantity = f"{case}: steady state, bracket of {ds.attrs.get('bracket_starts', 'two starts')}"
        measured = (f"Δy {plus_minus(*_bracket_pair(ds, 0), 3)} / {plus_minus(*_bracket_pair(ds, 1), 3)} d "
                    f"after {result.time:.0f} (d/g)^½")
        if not ds.attrs.get("bracket_bracketed", True):
            note_tail = ("; the two starts do not lie on opposite sides of their common Δy: "
                         "not a bracket")
        else:
            note_tail = ""
        if status == STEADY:
            verdict_text = CERTIFIED
            note = f"the two starts agreed: {result.summary()}"
        else:
            verdict_text = NOT_CERTIFIED
            note = (f"{status}: {result.summary()}; longest equilibration "
                    f"{float(ds.attrs.get('protocol_max_equilibration_time', float('nan'))):.0f} (d/g)^½")
        note += note_tail
        rows.append(_row(quantity, "-", measured, verdict_text, note, "§2 (protocol), §4.2",
                         key=f"certification/{case}"))
    return rows


def _bracket_pair(ds, index: int) -> tuple[float, float]:
    """(Δy, its window error) of start ``index`` at the bracket's last verdict."""
    return (float(np.atleast_1d(ds.attrs["bracket_separation"])[index]),
            float(np.atleast_1d(ds.attrs["bracket_separation_error"])[index]))


def headline_rows(coefficients, settings, fields, buoyancy=None, drag=None, diffusivity=None,
                  temperatures=None, segregation=None, comparisons=(), error_against_run_time=None) -> list[dict]:
    rows = []
    rows += buoyancy_rows(buoyancy)
    rows += certification_rows(fields)
    rows += drag_rows(coefficients, drag)
    rows += diffusivity_rows(diffusivity)
    rows += packing_rows(fields, settings)
    rows += temperature_rows(temperatures)
    rows += segregation_rows(segregation)
    rows += comparison_rows(comparisons)
    rows += error_against_run_time_rows(error_against_run_time)
    return rows


def left_out_reason(row: dict) -> str:
    """Why a row has no verdict, in words: its note, and the value it could not compare."""
    measured, note = str(row["measured"]), str(row["note"])
    if measured == NOT_SIMULATED:
        return NOT_SIMULATED
    if "±" in measured or NO_ERROR_ESTIMATE in measured:
        return f"{note}; measured {measured}, not compared" if note else f"measured {measured}, no verdict"
    return "; ".join(x for x in (measured, note) if x)


def split_measured(rows) -> tuple[list[dict], list[dict]]:
    """(rows with a verdict, [{quantity, reason, paper, section}] of the rows without one).

    The first go into the headline table; the second are what the scene does not measure
    (:func:`not_measured_line`)."""
    shown = [r for r in rows if r["verdict"] != INSUFFICIENT]
    left_out = [{"quantity": r["quantity"], "reason": left_out_reason(r), "paper": r["paper"],
                 "section": r["section"]} for r in rows if r["verdict"] == INSUFFICIENT]
    return shown, left_out


def not_measured_line(left_out) -> str:
    """'Not measured by this scene: <quantity> (<reason>); …' ('' when everything is
    measured); quantities with the same reason are listed together before it."""
    if not left_out:
        return ""
    by_reason: dict[str, list[str]] = {}
    for r in left_out:  # quantities sharing a reason ('not simulated') are named together
        by_reason.setdefault(r["reason"], []).append(r["quantity"])
    return "Not measured by this scene: " + "; ".join(
        f"{', '.join(quantities)} ({reason})" for reason, quantities in by_reason.items())


# ----------------------------------------------------------------------------- the reference scene
#: where the committed results of the reference scene live, relative to the workflow's directory
REFERENCE_HEADLINE = "reference/headline.json"
#: the committed reference scenes' headlines, shown beside every other scene's: the base
#: flows and tracers (``reference``) and the mixtures (``reference_mixtures``)
REFERENCE_HEADLINES = (REFERENCE_HEADLINE, "reference_mixtures/headline.json")


def read_reference(path) -> dict | None:
    """The reference scene's published headline document (``reference/headline.json``: its
    scene name, rows and provenance), or None where there is no such file."""
    if path is None or not Path(path).is_file():
        return None
    doc = json.loads(Path(path).read_text())
    if "rows" not in doc:
        raise ValueError(f"{path}: not a headline document (no 'rows')")
    return doc


def read_references(paths) -> dict | None:
    """The published headlines of ``paths`` (a path or a list; missing files skipped) as
    one document: the scenes' names joined, their rows (the first file's row where two share
    a key), the provenance of each scene, and the files; None where none exists."""
    if paths is None:
        return None
    paths = [paths] if isinstance(paths, (str, Path)) else list(paths)
    found = [(path, read_reference(path)) for path in paths]
    docs = [(path, doc) for path, doc in found if doc is not None]
    if not docs:
        return None
    rows, seen = [], set()
    for _, doc in docs:
        for row in doc["rows"]:
            key = row.get("key", row["quantity"])
            if key not in seen:
                seen.add(key)
                rows.append(row)
    merged = {"scene": " + ".join(doc["scene"] for _, doc in docs), "rows": rows,
              "files": [str(Path(path).relative_to(Path(path).parents[1])) for path, _ in docs]}
    if len(docs) == 1:
        merged["provenance"] = docs[0][1].get("provenance", {})
    else:
        merged["provenance"] = {doc["scene"]: doc.get("provenance", {}).get("commit", "")
                                for _, doc in docs}
    return merged


def beside_reference(rows, reference: dict | None) -> list[dict]:
    """``rows`` with ``"reference"`` added to each: the reference scene's measured value and
    verdict of the row with the same key (``None`` where the reference has no such row, or
    where there is no reference).  Rows without a key match on their quantity."""
    by_key = {r.get("key", r["quantity"]): r for r in (reference or {}).get("rows", [])}
    out = []
    for row in rows:
        ref = by_key.get(row.get("key", row["quantity"]))
        out.append({**row, "reference": None if ref is None else
                    {"measured": ref["measured"], "verdict": ref["verdict"]}})
    return out


def reference_only(rows, reference: dict | None) -> list[dict]:
    """The reference scene's rows (with a verdict) whose quantity this scene does not
    measure: the reference's answer where the scene has none."""
    own = {r.get("key", r["quantity"]) for r in rows if r["verdict"] != INSUFFICIENT}
    return [r for r in (reference or {}).get("rows", []) if r.get("key", r["quantity"]) not in own]
