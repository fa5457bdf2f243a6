"""Headline rows of the base flows: the rheology of this DEM against table 2 (§3.3), the
buoyancy of tables 3-4 and φ(θ) (§4.1, §5)."""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

from analysis.continuum import TABLE2, predict
from analysis.core import paper
from analysis.core.formatting import plus_minus
from analysis.fields.bulk_region import bulk_mean_packing_fraction
from analysis.fields.finished_cases import AnalysisSettings, is_steady
from analysis.report.headline.common import (
    AGREE,
    DISAGREE,
    INSUFFICIENT,
    NOT_SIMULATED,
    _row,
    verdict,
)


def rheology_packing_fraction(theta_deg: float) -> float:
    """φ of the paper's rheology (table 2, eq. 3.34) at inclination θ: uniform in the model,
    so read off the closed-form prediction of a one-species layer."""
    prediction = predict(theta_deg, 1.0, 0.0, 1.0, rheology=TABLE2, n_points=2)
    return float(prediction.attrs["packing_fraction_value"])


#: table 2 as printed (its one home is analysis.continuum.TABLE2; the print sets the
#: uncertainty: half a unit of the last digit, of the angle for μ_s and μ_m; "2/30" exact)
TABLE2_PRINTED = {"phi_max": ("0.59", 0.005), "phi_min": ("0.44", 0.005), "I0": ("0.434", 0.0005),
                  "mu_s": ("tan 20.16° = 0.3671", 0.005), "mu_m": ("tan 37.65° = 0.7715", 0.005),
                  "a": ("2/30 = 0.0667", 0.0)}
RHEOLOGY_SYMBOLS = {"mu_s": "μ_s", "mu_m": "μ_m", "I0": "I_0", "phi_max": "φ_max",
                    "phi_min": "φ_min", "a": "a"}
RHEOLOGY_EQUATIONS = {"mu_s": "3.38", "mu_m": "3.38", "I0": "3.38", "phi_max": "3.34",
                      "phi_min": "3.34", "a": "3.33"}


def _table2_uncertainty(name: str) -> float:
    """σ of the printed table-2 value (for μ_s, μ_m the angle's half digit, propagated)."""
    printed, half_digit = TABLE2_PRINTED[name]
    if name in ("mu_s", "mu_m"):
        angle = math.degrees(math.atan(float(getattr(TABLE2, name))))
        return math.radians(half_digit) / math.cos(math.radians(angle)) ** 2
    return half_digit


def rheology_rows(fit: dict | None) -> list[dict]:
    """The rheology of this DEM (:mod:`analysis.fits.rheology`, ``rheology.json``) against
    table 2: one row per parameter, one per law on whether one law fits every inclination,
    and one on whether the scene's mixtures lie on the base flows' laws."""
    if not fit:
        return []
    section = "§3.3, table 2"
    flows = fit["flows"]
    thetas = ", ".join(f"{f['theta_deg']:g}" for f in flows)
    heights = ", ".join(sorted({f"{f['height']:g}" for f in flows}))
    span = (f"{len(flows)} base flows (θ = {thetas}°, H = {heights} d), bulk bins "
            f"{fit['bulk_exclusion']:g} d from the base and the surface, {fit['error_method']}")
    order = fit["parameter_order"]
    correlation = np.array(fit["correlation"])
    rows = []
    for name, entry in fit["parameters"].items():
        printed, _ = TABLE2_PRINTED[name]
        note = span
        if name in ("mu_m", "I0"):
            r = correlation[order.index("mu_m"), order.index("I0")]
            note = (f"μ_m and I_0 correlate {r:+.2f} over I = "
                    f"{min(f['inertial_number'] for f in flows):.2f}–"
                    f"{max(f['inertial_number'] for f in flows):.2f}: nearly degenerate; " + span)
        rows.append(_row(f"{RHEOLOGY_SYMBOLS[name]} (eq. {RHEOLOGY_EQUATIONS[name]}) of this DEM",
                         printed, plus_minus(entry["value"], entry["stderr"], 4),
                         verdict(entry["value"], entry["stderr"], entry["table2"],
                                 _table2_uncertainty(name)),
                         note, section, key=f"rheology/{name}"))
    laws = {"friction": "μ(I) (eq. 3.38)", "packing": "φ(I) (eq. 3.34)", "a": "a (eq. 3.33)"}
    for law, test in fit["one_law_tests"].items():
        rows.append(_row(f"one {laws[law]} for every inclination", "one law (table 2)",
                         f"χ² {test['chi2']:.1f} for {test['dof']} dof, p = {test['p_value']:.2f}",
                         AGREE if test["one_law"] else DISAGREE,
                         f"p from a parametric bootstrap with each flow's block scatter; "
                         f"'one law' when p ≥ {fit['one_law_p_threshold']:g}", section,
                         key=f"rheology/one_law/{law}"))
    for check in fit.get("checks", []):
        z = max(abs(check["friction_coefficient_z"]), abs(check["packing_fraction_z"]))
        rows.append(_row(f"{check['case']} (H = {check['height']:g} d) on the base flows' μ(I), φ(I)",
                         "one law (table 2)",
                         f"μ {check['friction_coefficient_z']:+.1f}σ, φ {check['packing_fraction_z']:+.1f}σ "
                         f"at I = {check['inertial_number']:.3f}",
                         AGREE if z <= 2.0 else DISAGREE,
                         "not fitted: residual from the fitted law in units of its own block "
                         "error and the law's (ρ_mix of eq. 3.35 from the local f)", section,
                         key=f"rheology/check/{check['case']}"))
    excluded = fit.get("excluded_flows", [])
    if excluded:
        rows[0]["note"] += "; left out (not steady): " + ", ".join(
            f"{e['case']} ({e['status']})" for e in excluded)
    return rows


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
