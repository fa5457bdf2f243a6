"""Headline rows of the mixtures (§4.2): each bracket's certificate, b and D_H/D_L (fig 12,
fig 8), T_E/T_K (figs 9, 11) and the segregation check (eq. 3.29, figs 13-14)."""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

from analysis.core import paper
from analysis.core.formatting import is_finite_number, plus_minus
from analysis.fields.bracket_forecast import dataset_forecast
from analysis.fields.finished_cases import steady_state_status
from analysis.fields.steady_state import ONE_SIDED, STEADY
from analysis.fits.diffusivity_fit import species_ratio_by_inclination
from analysis.fits.regression import fit_line
from analysis.report.headline.common import (
    AGREE,
    CERTIFIED,
    DISAGREE,
    GRANULAR_TEMPERATURE_DEFINITION,
    INSUFFICIENT,
    NOT_CERTIFIED,
    PER_COMPONENT_FACTOR,
    _row,
    one_sided_note,
    verdict,
)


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
    for entry in species_ratio_by_inclination(diffusivity, a.get("error_floor", 0.0)):
        theta = entry["theta_deg"]
        rows.append(_row(f"D_H / D_L at θ = {theta:g}°", f"{ratio_ref.value:g} (equal, except at "
                         "the steepest θ)", plus_minus(entry["ratio"], entry["stderr"]),
                         verdict(entry["ratio"], entry["stderr"], ratio_ref.value,
                                 ratio_ref.uncertainty),
                         f"{entry['n_points']} bins holding both species ({entry['cases']}); "
                         "error: the fit's, Birge-inflated (correlated bins: it understates)",
                         section, f"diffusivity_species_ratio/theta{theta:g}"))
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


def temperature_case_rows(temperatures: xr.Dataset | None) -> list[dict]:
    """T_E/T_K of each certified mixture (median over its bulk bins) against the paper's "one
    to two orders of magnitude", with T_K of eq. 4.1 both ways: 3-component u² (the verdict;
    :data:`GRANULAR_TEMPERATURE_DEFINITION` argues the choice) and per component."""
    if temperatures is None:
        return []
    lo, hi = paper.TEMPERATURE_RATIO_RANGE.value
    rows = []
    for case in temperatures["case"].values:
        row = temperatures.sel(case=case)
        if str(row["steady_state_status"].values) != STEADY:
            continue
        ratio = row["temperature_ratio"].values
        in_bulk = (np.nan_to_num(row["in_bulk"].values) == 1) & np.isfinite(ratio) & (ratio > 0)
        if not in_bulk.any():
            continue
        median = float(np.median(ratio[in_bulk]))
        per_component = PER_COMPONENT_FACTOR * median
        would_be = AGREE if lo <= per_component <= hi else DISAGREE
        rows.append(_row(f"T_E / T_K, {case} (median over its bulk bins)", f"{lo:g}-{hi:g}",
                         f"{median:.3g} (3-component u²; per component {per_component:.3g})",
                         AGREE if lo <= median <= hi else DISAGREE,
                         f"{int(in_bulk.sum())} bulk bins, range {ratio[in_bulk].min():.3g}-"
                         f"{ratio[in_bulk].max():.3g}; with T_K per component: {would_be}",
                         "section 4.2, figs 9, 11", f"temperature_ratio/{case}"))
    return rows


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
        implied = float(r["drag_coefficient_implied"]) if "drag_coefficient_implied" in r else math.nan
        if is_finite_number(implied) and status == STEADY:
            used = float(r["drag_coefficient_used"])
            implied_err = float(r["drag_coefficient_implied_stderr"])
            rows.append(_row(f"c implied by the segregation check, {case}",
                             f"c(φ) of the tracers there: {used:.3g}",
                             plus_minus(implied, implied_err), v,
                             f"c_used / slope ratio ({plus_minus(ratio, err)}); the verdict is "
                             "the slope ratio's (the same test; c_used/r propagated to first "
                             "order reads 2σ differently away from r = 1); the error includes "
                             "the tracer fit's: a c that fits this mixture, for the predictor "
                             "and for c's dependence on m_H", section,
                             f"drag_from_segregation/{case}"))
    return rows + mass_ratio_rows(check)


def mass_ratio_rows(check: xr.Dataset) -> list[dict]:
    """Does c depend on m_H?  (Issue 33 point 3; §4.2, fig 14: the check "in good agreement …
    for different mass ratios … no fitted parameters", with c from the tracers.)  For each
    (θ, f_T) with certified mixtures at two or more m_H, the weighted straight line of the
    segregation slope ratio against m_H (:func:`analysis.fits.regression.fit_line`); a c that
    depends on m_H tilts it (the ratio is c(φ) over the c the mixture implies).  Errors: the
    fits' statistical ones, without c(φ)'s, which is common to the sweep (one θ, nearly one φ)
    and scales every ratio alike (it cannot tilt a flat line).  Verdict: agree (no dependence
    on m_H found; the note gives the smallest change that would show) where the slope is
    within 2σ of zero.  A sweep with fewer than two certified m_H with a finite ratio and
    error gives an insufficient row; a check without m_H none."""
    names = ("theta_deg", "heavy_fraction_total", "mass_ratio", "steady_state_status")
    if not all(name in check for name in names):
        return []
    groups: dict[tuple[float, float], list[tuple[str, float, bool]]] = {}
    for case in check["case"].values:
        r = check.sel(case=case)
        key = (float(r["theta_deg"]), float(r["heavy_fraction_total"]))
        groups.setdefault(key, []).append((str(case), float(r["mass_ratio"]),
                                           str(r["steady_state_status"].values) == STEADY))
    rows = []
    for (theta, fraction), members in sorted(groups.items()):
        if len({m for _, m, _ in members}) < 2:
            continue
        quantity = (f"segregation slope ratio along m_H at θ = {theta:g}°, f_T = {fraction:g} "
                    "(c's dependence on m_H)")
        paper_text = ("unchanged (fig 14: \"in good agreement ... for different mass ratios ... "
                      "no fitted parameters\", c from the tracers)")
        key = f"trend/mass_ratio/segregation_slope_ratio/theta{theta:g}_fT{fraction:g}"
        certified = [(c, m) for c, m, ok in members if ok]
        left_out = [c for c, _, ok in members if not ok]
        tail = f"; left out (not certified): {', '.join(left_out)}" if left_out else ""
        if len({m for _, m in certified}) < 2:
            rows.append(_row(quantity, paper_text, f"{len(certified)} certified m_H", INSUFFICIENT,
                             "a trend needs certified mixtures at two mass ratios" + tail,
                             "eq. 3.29, fig 14", key))
            continue
        ratios = [(m, float(check.sel(case=c)["slope_ratio"]),
                   float(check.sel(case=c)["slope_ratio_stderr"])) for c, m in certified]
        ratios = [(m, r, e) for m, r, e in ratios if is_finite_number(r) and is_finite_number(e) and e > 0]
        masses = [m for m, _, _ in ratios]
        line = fit_line(masses, [r for _, r, _ in ratios], [e for _, _, e in ratios])
        slope, err = line.slope, line.slope_stderr
        if len(set(masses)) < 2 or not (is_finite_number(slope) and is_finite_number(err) and err > 0):
            rows.append(_row(quantity, paper_text, f"{len(set(masses))} m_H with a ratio and its error",
                             INSUFFICIENT, "a trend needs certified mixtures at two mass ratios, "
                             "each with a finite slope ratio and error" + tail, "eq. 3.29, fig 14", key))
            continue
        v = AGREE if abs(slope) <= 2 * err else DISAGREE
        implied = []
        for c, m in certified:
            r = check.sel(case=c)
            if "drag_coefficient_implied" in r and is_finite_number(float(r["drag_coefficient_implied"])):
                implied.append(f"m_H {m:g}: ratio {plus_minus(float(r['slope_ratio']), float(r['slope_ratio_stderr']))}, "
                               f"c {plus_minus(float(r['drag_coefficient_implied']), float(r['drag_coefficient_implied_stderr']))}")
            else:
                implied.append(f"m_H {m:g}: ratio {plus_minus(float(r['slope_ratio']), float(r['slope_ratio_stderr']))}")
        note = (f"slope {plus_minus(slope, err)} per unit of m_H ({slope / err:+.1f}σ; a change of "
                f"the ratio smaller than {2 * err * (max(masses) - min(masses)):.2g} over m_H "
                f"{min(masses):g}–{max(masses):g} would not show at 2σ); "
                + "; ".join(implied)
                + "; the line's errors are the ratios' statistical ones (c(φ)'s is common to the "
                "sweep and scales every ratio alike), the c's carry c(φ)'s too"
                + tail)
        rows.append(_row(quantity, paper_text, f"slope {plus_minus(slope, err)}", v, note,
                         "eq. 3.29, fig 14", key))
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
