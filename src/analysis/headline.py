"""Headline table of the report: each number the paper states beside the measured value.

Paper numbers and where they come from (Tripathi & Khakhar 2013):

* F_b/cosθ at θ = 23, 25, 27, 29° (table 3, μp = 0.5) and at μp = 1, 2 (table 4, θ = 25°);
  theory F_b/cosθ = 1 (eq. 3.25) for inclinations the tables do not list;
* c ≈ 3 and falling with φ (§4.1, fig 5);
* b = 0.041 (§4.2, fig 12); D_H = D_L (fig 8);
* φ from 0.58 (θ = 22°) to 0.50 (θ = 29°) (§5);
* maximum Re = ρ_m v/η = 0.185 (§4.1; tracers m_H = 2–20, θ = 22–29°);
* T_E/T_K between 10 and 100, "one to two orders of magnitude" (§4.2, figs 9, 11);
* slope of [f(1−f)]⁻¹ df/dy against 1/T_E equal to −(m_H − 1)cosθ (figs 13–14);
* predictor matches DEM (figs 15–17; no number given).

Verdicts.  "agree" when |measured − paper| ≤ 2 sqrt(σ_measured² + σ_paper²), "disagree"
otherwise, "insufficient data" when the scene cannot measure the number (not simulated, no
error estimate, too few points), "inconclusive" for a sign test whose 2σ interval contains
zero.  σ_paper is the printed ± where the paper gives one, else half a unit of the last
printed digit (0.041 → 0.0005).  For φ at inclinations other than 22° and 29° the reference
is the paper's own rheology (table 2, eq. 3.34), with σ_paper its disagreement with the
paper's 0.50 at 29°.  Max Re is compared as a number only when the scene's tracer sweep
reaches the paper's (m_H = 20, θ = 22–29°); otherwise the paper's claim Re < 1 is tested.
"""

from __future__ import annotations

import html
import math

import numpy as np
import xarray as xr

from .buoyancy import PAPER_TABLE3, PAPER_TABLE4
from .bulk_region import bulk_mask
from .cases import AnalysisSettings, case_table, is_steady
from .continuum._rheology import TABLE2, flow_constants
from .diffusivity_fit import PAPER_DIFFUSIVITY_SLOPE
from .drag import PAPER_DRAG_COEFFICIENT, PAPER_MAX_REYNOLDS
from .effective_temperature import PAPER_TEMPERATURE_RATIO_RANGE
from .figures import html_page
from .regression import weighted_mean

PAPER_PACKING_RANGE = {22.0: 0.58, 29.0: 0.50}
PAPER_TRACER_SWEEP = {"mass_ratio_max": 20.0, "theta_min": 22.0, "theta_max": 29.0}
AGREE, DISAGREE, INSUFFICIENT, INCONCLUSIVE = "agree", "disagree", "insufficient data", "inconclusive"
NOT_SIMULATED = "not simulated"  # measured value of a row whose parameters the scene never ran


def digit_uncertainty(printed: str) -> float:
    """Half a unit of the last printed digit: '0.041' -> 0.0005, '3' -> 0.5."""
    decimals = len(printed.split(".")[1]) if "." in printed else 0
    return 0.5 * 10.0 ** (-decimals)


def _finite(x) -> bool:
    return x is not None and isinstance(x, (int, float, np.floating, np.integer)) and math.isfinite(float(x))


def verdict(measured, measured_err, paper, paper_err, k: float = 2.0) -> str:
    if not (_finite(measured) and _finite(measured_err)):
        return INSUFFICIENT
    sigma = math.hypot(float(measured_err), float(paper_err))
    return AGREE if abs(float(measured) - float(paper)) <= k * sigma else DISAGREE


def sign_verdict(value, err, expected_sign: int, k: float = 2.0) -> str:
    if not (_finite(value) and _finite(err)):
        return INSUFFICIENT
    if expected_sign * value - k * err > 0:
        return AGREE
    if expected_sign * value + k * err < 0:
        return DISAGREE
    return INCONCLUSIVE


def _row(quantity, paper, measured, verdict_text, note="", section=""):
    return {"quantity": quantity, "paper": paper, "measured": measured, "verdict": verdict_text,
            "note": note, "section": section}


def _pm(value, err, digits=3):
    if not _finite(value):
        return "n/a"
    if not _finite(err):
        return f"{value:.{digits}f} (no error estimate)"
    return f"{value:.{digits}f} ± {err:.{digits}f}"


def _bulk_packing(ds: xr.Dataset, settings: AnalysisSettings):
    mask = bulk_mask(ds, settings.bulk_exclusion, settings.surface_ratio)
    phi = ds["packing_fraction"].values[mask]
    err = ds["packing_fraction_stderr"].values[mask]
    ok = np.isfinite(phi)
    if not ok.any():
        return math.nan, math.nan
    return float(np.mean(phi[ok])), float(np.sqrt(np.nansum(err[ok] ** 2)) / ok.sum())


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

    for theta, ((fb, fb_err), _, _) in sorted(PAPER_TABLE3.items()):
        hit = lookup(theta, 0.5)
        if hit is None:
            rows.append(_row(f"F_b/cosθ at θ = {theta:g}°, μp = 0.5", f"{fb:.2f} ± {fb_err:.2f}",
                             NOT_SIMULATED, INSUFFICIENT, "scene has no base case here", section))
            continue
        v, e, status, _ = hit
        rows.append(_row(f"F_b/cosθ at θ = {theta:g}°, μp = 0.5", f"{fb:.2f} ± {fb_err:.2f}",
                         _pm(v, e), verdict(v, e, fb, fb_err) if status == "steady" else INSUFFICIENT,
                         "" if status == "steady" else f"base flow {status}", section))
    for mu, ((fb, fb_err), _, _) in sorted(PAPER_TABLE4.items()):
        if mu == 0.5:
            continue  # same entry as table 3 at 25°
        hit = lookup(25.0, mu)
        label = f"F_b/cosθ at θ = 25°, μp = {mu:g}"
        if hit is None:
            rows.append(_row(label, f"{fb:.2f} ± {fb_err:.2f}", NOT_SIMULATED, INSUFFICIENT,
                             "scene has no base case here", section))
            continue
        v, e, status, _ = hit
        rows.append(_row(label, f"{fb:.2f} ± {fb_err:.2f}", _pm(v, e),
                         verdict(v, e, fb, fb_err) if status == "steady" else INSUFFICIENT,
                         "" if status == "steady" else f"base flow {status}", section))
    for (theta, mu), i in sorted(measured.items()):
        in_tables = (mu == 0.5 and theta in PAPER_TABLE3) or (theta == 25.0 and mu in PAPER_TABLE4)
        v, e, status, _ = lookup(theta, mu)
        if not in_tables:
            rows.append(_row(f"F_b/cosθ at θ = {theta:g}°, μp = {mu:g}", "1 (theory, eq. 3.25)",
                             _pm(v, e), verdict(v, e, 1.0, 0.0) if status == "steady" else INSUFFICIENT,
                             "inclination not in table 3: compared with the theory", section))
        var = "buoyancy_tangential_over_cos_theta"
        t, te = float(buoyancy[var].values[i]), float(buoyancy[f"{var}_stderr"].values[i])
        if mu == 0.5 and theta in PAPER_TABLE3:
            ref = PAPER_TABLE3[theta][2]
        elif theta == 25.0 and mu in PAPER_TABLE4:
            ref = PAPER_TABLE4[mu][2]
        else:
            ref = None
        if ref is not None:
            rows.append(_row(f"F_t/cosθ at θ = {theta:g}°, μp = {mu:g} (tangential part)",
                             f"{ref[0]:.2f} ± {ref[1]:.2f}", _pm(t, te),
                             verdict(t, te, ref[0], ref[1]) if status == "steady" else INSUFFICIENT,
                             "buoyancy from normal forces; tangential part negligible", section))
    return rows


def drag_rows(coefficients: dict, drag: xr.Dataset | None) -> list[dict]:
    section = "section 4.1, figs 4-5"
    c_paper = f"≈ {PAPER_DRAG_COEFFICIENT:g} (Newtonian value)"
    c_sigma = digit_uncertainty(f"{PAPER_DRAG_COEFFICIENT:g}")
    if drag is None:
        return [
            _row("c (Stokes drag coefficient)", c_paper, f"configured c = {coefficients['c_configured']:g}",
                 INSUFFICIENT, coefficients["c_source"], section),
            _row("trend of c with φ", "c decreases with φ", "not measured", INSUFFICIENT,
                 "scene has no tracer study", section),
            _row("max Re = ρ_m v/η", f"{PAPER_MAX_REYNOLDS:g}", "not measured", INSUFFICIENT,
                 "scene has no tracer study", section),
        ]
    rows = []
    c_points = [p for p in coefficients["c"] if p["c"] is not None]
    for p in coefficients["c"]:
        rows.append(_row(f"c at θ = {p['theta_deg']:g}° (φ = {p['packing_fraction'] or float('nan'):.3f})",
                         c_paper, _pm(p["c"], p["c_stderr"]),
                         verdict(p["c"], p["c_stderr"], PAPER_DRAG_COEFFICIENT, c_sigma),
                         "; ".join(x for x in (p.get("note", ""), f"{p['n_cases']:.0f} tracer case(s); error: "
                                               + coefficients.get("c_error_method", "")) if x), section))
    if len(c_points) >= 2:
        pooled, pooled_err = weighted_mean([p["c"] for p in c_points],
                                           [p["c_stderr"] if p["c_stderr"] is not None else np.nan for p in c_points])
        rows.append(_row("c, weighted mean over θ", c_paper, _pm(pooled, pooled_err),
                         verdict(pooled, pooled_err, PAPER_DRAG_COEFFICIENT, c_sigma), "", section))
    fit = coefficients.get("c_of_phi")
    if fit:
        rows.append(_row("trend of c with φ: slope dc/dφ", "negative (c decreases with φ)",
                         _pm(fit["slope"], fit["slope_stderr"], 2),
                         sign_verdict(fit["slope"], fit["slope_stderr"], -1),
                         f"c(φ) = {fit['intercept']:.3g} + ({fit['slope']:.3g}) φ over {fit['n_points']} inclinations",
                         section))
    else:
        rows.append(_row("trend of c with φ: slope dc/dφ", "negative (c decreases with φ)",
                         "not measurable", INSUFFICIENT,
                         f"c fitted at {len(c_points)} inclination(s); a trend needs two or more", section))
    used = drag["used"].values == 1
    re = drag["reynolds_number"].values
    if used.any() and np.isfinite(re[used]).any():
        i = int(np.nanargmax(np.where(used, re, -np.inf)))
        v, ve = drag["sinking_velocity"].values[i], drag["sinking_velocity_stderr"].values[i]
        re_err = abs(re[i] * ve / v) if _finite(ve) and v != 0 else math.nan
        thetas = drag["theta_deg"].values[used]
        masses = drag["mass_ratio"].values[used]
        comparable = (masses.max() >= PAPER_TRACER_SWEEP["mass_ratio_max"]
                      and thetas.min() <= PAPER_TRACER_SWEEP["theta_min"]
                      and thetas.max() >= PAPER_TRACER_SWEEP["theta_max"])
        if comparable:
            rows.append(_row("max Re = ρ_m v/η", f"{PAPER_MAX_REYNOLDS:g}", _pm(re[i], re_err),
                             verdict(re[i], re_err, PAPER_MAX_REYNOLDS, digit_uncertainty(f"{PAPER_MAX_REYNOLDS:g}")),
                             f"at {drag['tracer_case'].values[i]}", section))
        else:
            ok = _finite(re_err)
            rows.append(_row("max Re = ρ_m v/η", f"{PAPER_MAX_REYNOLDS:g} (claim: Re ≪ 1)",
                             _pm(re[i], re_err),
                             (AGREE if re[i] + 2 * re_err < 1 else DISAGREE) if ok else INSUFFICIENT,
                             f"at {drag['tracer_case'].values[i]}; value not comparable with 0.185 "
                             f"(scene's tracers: m_H ≤ {masses.max():g}, θ = "
                             + (f"{thetas.min():g}" if thetas.min() == thetas.max() else f"{thetas.min():g}-{thetas.max():g}")
                             + "°; "
                             "paper m_H ≤ 20, θ = 22-29°): tested Re < 1", section))
    else:
        rows.append(_row("max Re = ρ_m v/η", f"{PAPER_MAX_REYNOLDS:g}", "no usable tracer case",
                         INSUFFICIENT, "", section))
    return rows


def diffusivity_rows(diffusivity: xr.Dataset | None) -> list[dict]:
    section = "section 4.2, figs 8, 12"
    if diffusivity is None:
        return [_row("b of D = b γ̇", f"{PAPER_DIFFUSIVITY_SLOPE:g}", "not fitted", INSUFFICIENT,
                     "scene has no mixture study: the configured b is used", section)]
    a = diffusivity.attrs
    rows = [_row("b of D = b γ̇", f"{PAPER_DIFFUSIVITY_SLOPE:g}", _pm(a["b"], a["b_stderr"], 4),
                 verdict(a["b"], a["b_stderr"], PAPER_DIFFUSIVITY_SLOPE,
                         digit_uncertainty(f"{PAPER_DIFFUSIVITY_SLOPE:g}")),
                 f"{a['b_n_points']} bulk bins; error: {a.get('b_error_method', '')}"
                 + (f"; fit χ²/ν = {a['b_chi2_reduced']:.2g}" if _finite(a["b_chi2_reduced"]) else ""),
                 section)]
    rows.append(_row("D_H / D_L (slope of D_H against D_L)", "1 (equal, except at the steepest θ)",
                     _pm(a["species_ratio"], a["species_ratio_stderr"]),
                     verdict(a["species_ratio"], a["species_ratio_stderr"], 1.0, 0.0),
                     f"{a['species_ratio_n_points']} bins holding both species", section))
    return rows


def packing_rows(fields, settings: AnalysisSettings) -> list[dict]:
    section = "section 5 (figs 3, 6)"
    by_theta = {}
    for ds in fields:
        if ds.attrs.get("study") in ("base", "mixture") and is_steady(ds):
            by_theta.setdefault(float(ds.attrs["theta_deg"]), []).append(_bulk_packing(ds, settings))
    paper_text = "0.58 (θ = 22°) → 0.50 (θ = 29°)"
    if not by_theta:
        return [_row("φ range over θ", paper_text, "no steady case", INSUFFICIENT, "", section)]
    rheology_sigma = abs(flow_constants(29.0, TABLE2).packing_fraction - PAPER_PACKING_RANGE[29.0])
    rows = []
    ends = sorted({min(by_theta), max(by_theta)})
    for theta in ends:
        values = np.array([v for v, _ in by_theta[theta]])
        errors = np.array([e for _, e in by_theta[theta]])
        phi = float(np.mean(values))
        err = float(np.sqrt(np.sum(errors**2)) / len(errors))
        if theta in PAPER_PACKING_RANGE:
            ref, ref_sigma = PAPER_PACKING_RANGE[theta], digit_uncertainty(f"{PAPER_PACKING_RANGE[theta]:.2f}")
            paper = f"{ref:.2f}"
            note = ""
        else:
            ref = flow_constants(theta, TABLE2).packing_fraction
            ref_sigma = rheology_sigma
            paper = f"{ref:.3f} (table-2 rheology at {theta:g}°)"
            note = (f"paper states {paper_text}; at {theta:g}° the reference is the paper's "
                    f"rheology (eq. 3.34), ± {rheology_sigma:.3f} (its miss at 29°)")
        which = "only" if len(ends) == 1 else ("lowest" if theta == ends[0] else "highest")
        rows.append(_row(f"bulk φ at θ = {theta:g}° ({which} θ of the scene)",
                         paper, _pm(phi, err), verdict(phi, err, ref, ref_sigma), note, section))
    if len(ends) == 1:
        rows.append(_row("φ range over θ", paper_text, "one inclination only", INSUFFICIENT, "", section))
    return rows


def temperature_rows(temperatures: xr.Dataset | None) -> list[dict]:
    section = "section 4.2, figs 9, 11"
    lo, hi = PAPER_TEMPERATURE_RATIO_RANGE
    if temperatures is None:
        return [_row("T_E / T_K", f"{lo:g}-{hi:g}", "no mixture study", INSUFFICIENT, "", section)]
    a = temperatures.attrs
    n = a["bulk_temperature_ratio_n_bins"]
    if not n:
        flagged = [f"{c} ({st})" for c, st in zip(temperatures["case"].values,
                                                  temperatures["steady_state_status"].values)
                   if st != "steady"]
        return [_row("T_E / T_K", f"{lo:g}-{hi:g}", "no bulk bin of a steady mixture", INSUFFICIENT,
                     ("not steady: " + ", ".join(flagged) + " (profiles shown in figs 9, 11)") if flagged else "",
                     section)]
    med = a["bulk_temperature_ratio_median"]
    return [_row("T_E / T_K (median over bulk bins)", f"{lo:g}-{hi:g} (one to two orders of magnitude)",
                 f"{med:.3g} (range {a['bulk_temperature_ratio_min']:.3g}-{a['bulk_temperature_ratio_max']:.3g}, {n} bins)",
                 AGREE if lo <= med <= hi else DISAGREE, f"c: {a.get('drag_coefficient_model', '')}", section)]


def segregation_rows(check: xr.Dataset | None) -> list[dict]:
    section = "eq. 3.29, figs 13-14"
    if check is None:
        return []
    rows = []
    for case in check["case"].values:
        r = check.sel(case=case)
        status = str(r["steady_state_status"].values)
        ratio, err = float(r["slope_ratio"]), float(r["slope_ratio_stderr"])
        text = _pm(ratio, err)
        v = verdict(ratio, err, 1.0, 0.0) if status == "steady" else INSUFFICIENT
        rows.append(_row(f"slope of [f(1-f)]⁻¹df/dy vs 1/T_E over -(m_H-1)cosθ, {case}", "1 (no fitted parameter)",
                         text, v, f"{int(r['n_points'])} bins" + ("" if status == "steady" else f"; case {status}"),
                         section))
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
        if not _finite(norm):
            v = INSUFFICIENT
        elif status != "steady":
            v = INSUFFICIENT
        else:
            v = AGREE if norm <= 2.0 else DISAGREE
        rows.append(_row(f"predictor vs DEM f(y), {comp.attrs['case']}", "matches well (no number given)",
                         f"RMS {rms:.3g}, max {comp['max_abs_difference'].values[i]:.3g}, RMS/σ = {norm:.3g}",
                         v, f"agree = within 2σ of the DEM on average (RMS/σ ≤ 2); other RMS: {others}"
                         + ("" if status == "steady" else f"; case {status}"), section))
    return rows


def convergence_rows(convergence: xr.Dataset | None) -> list[dict]:
    if convergence is None:
        return []
    a = convergence.attrs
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
                         "error against run time"))
    return rows


def headline_rows(coefficients, settings, fields, buoyancy=None, drag=None, diffusivity=None,
                  temperatures=None, segregation=None, comparisons=(), convergence=None) -> list[dict]:
    rows = []
    rows += buoyancy_rows(buoyancy)
    rows += drag_rows(coefficients, drag)
    rows += diffusivity_rows(diffusivity)
    rows += packing_rows(fields, settings)
    rows += temperature_rows(temperatures)
    rows += segregation_rows(segregation)
    rows += comparison_rows(comparisons)
    rows += convergence_rows(convergence)
    return rows


def collapse_not_simulated(rows) -> list[dict]:
    """The rows for values the scene does not simulate merged into one row (at the place of
    the first), listing each quantity with the paper's value; the other rows unchanged."""
    missing = [r for r in rows if r["measured"] == NOT_SIMULATED]
    if len(missing) < 2:
        return list(rows)
    sections = list(dict.fromkeys(r["section"] for r in missing))
    merged = _row(f"{len(missing)} values at parameters this scene does not simulate",
                  "; ".join(f"{r['quantity']}: {r['paper']}" for r in missing), NOT_SIMULATED,
                  INSUFFICIENT, "the scene has no case at these parameters", "; ".join(sections))
    out, placed = [], False
    for r in rows:
        if r["measured"] != NOT_SIMULATED:
            out.append(r)
        elif not placed:
            out.append(merged)
            placed = True
    return out


def headline_html(scene_name: str, rows, coefficients: dict, fields) -> str:
    """The headline table (and the sources of b and c, and flagged cases) as an HTML page."""
    shown = collapse_not_simulated(rows)
    counts = {}
    for r in shown:
        counts[r["verdict"]] = counts.get(r["verdict"], 0) + 1
    flagged = [c for c in case_table(fields) if not c["used_in_fits"]]
    intro = [f"<p><b>Scene:</b> {html.escape(scene_name)}. "
             f"<b>Verdicts:</b> " + ", ".join(f"{k}: {v}" for k, v in sorted(counts.items())) + ".</p>",
             f"<p><b>b used by the predictor:</b> {coefficients['b_used']:.4g} ({html.escape(coefficients['b_source'])}). "
             f"<b>c used:</b> {html.escape(coefficients['c_model'])}.</p>"]
    if "configured" in coefficients.get("c_model_kind", ""):
        intro.append(f"<p class='insufficient'><b>This scene has no usable tracer fit: c is the configured "
                     f"value {coefficients['c_configured']:g}</b> ({html.escape(coefficients['c_source'])}).</p>")
    if flagged:
        intro.append("<p class='disagree'><b>Cases without a steady state (shown in the figures, "
                     "left out of the fits):</b> " + ", ".join(
                         f"{html.escape(c['study'])}/{html.escape(c['case'])} ({html.escape(c['steady_state_status'])})"
                         for c in flagged) + "</p>")
    else:
        intro.append("<p>Every case reached a steady state.</p>")
    cls = {AGREE: "agree", DISAGREE: "disagree", INSUFFICIENT: "insufficient", INCONCLUSIVE: "inconclusive"}
    body = ["<table id='headline-table'><tr><th>quantity</th><th>paper</th><th>measured</th>"
            "<th>verdict</th><th>where</th><th>note</th></tr>"]
    for r in shown:
        body.append(f"<tr class='{cls.get(r['verdict'], '')}'><td>{html.escape(r['quantity'])}</td>"
                    f"<td>{html.escape(r['paper'])}</td><td>{html.escape(r['measured'])}</td>"
                    f"<td><b>{html.escape(r['verdict'])}</b></td><td>{html.escape(r['section'])}</td>"
                    f"<td>{html.escape(r['note'])}</td></tr>")
    body.append("</table>")
    legend = ("<p>agree: |measured − paper| ≤ 2σ (σ combines the measured standard error and the "
              "paper's ± or half its last digit); insufficient data: the scene cannot measure it; "
              "inconclusive: sign test within 2σ of zero.</p>")
    return html_page(f"Headline: the paper's numbers against scene {scene_name}",
                     "".join(intro) + "".join(body) + legend)


def case_status_html(fields) -> str:
    rows = case_table(fields)
    head = ("<tr><th>study</th><th>case</th><th>θ</th><th>μp</th><th>m_H</th><th>f_T</th>"
            "<th>steady-state status</th><th>in fits</th><th>simulated time</th>"
            "<th>production time</th><th>wall s</th></tr>")
    body = []
    for r in rows:
        klass = "" if r["used_in_fits"] else " class='disagree'"
        body.append(f"<tr{klass}><td>{r['study']}</td><td>{r['case']}</td><td>{r['theta_deg']:g}</td>"
                    f"<td>{r['friction']:g}</td><td>{r['mass_ratio']:g}</td>"
                    f"<td>{r['heavy_fraction_total']:g}</td><td>{r['steady_state_status']}</td>"
                    f"<td>{'yes' if r['used_in_fits'] else 'no (flagged)'}</td>"
                    f"<td>{r['simulated_time']:.4g}</td><td>{r['production_time']:.4g}</td>"
                    f"<td>{r['wall_seconds']:.4g}</td></tr>")
    return html_page("DEM cases and their steady-state status",
                     f"<table id='case-status'>{head}{''.join(body)}</table>")
