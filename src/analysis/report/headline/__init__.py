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

One module per part of the paper: :mod:`.base_flow` (§3.3 rheology, §4.1 buoyancy, φ(θ)),
:mod:`.tracers` (§4.1 drag), :mod:`.mixtures` (§4.2), :mod:`.prediction` (§4.3),
:mod:`.run_time` (error against run time); :mod:`.common` holds the verdicts and the row,
:mod:`.references` the committed reference scenes.  This module assembles the table.
"""

from __future__ import annotations

from analysis.core.formatting import NO_ERROR_ESTIMATE
from analysis.report.headline.base_flow import (
    buoyancy_rows,
    packing_rows,
    rheology_packing_fraction,
    rheology_rows,
)
from analysis.report.headline.common import (
    AGREE,
    ANALYSIS_SETTINGS,
    CERTIFIED,
    DISAGREE,
    GRANULAR_TEMPERATURE_DEFINITION,
    INCONCLUSIVE,
    INSUFFICIENT,
    NOT_CERTIFIED,
    NOT_SIMULATED,
    one_sided_note,
    sign_verdict,
    verdict,
)
from analysis.report.headline.mixtures import (
    certification_rows,
    diffusivity_rows,
    one_sided_temperature_ratio,
    segregation_rows,
    temperature_case_rows,
    temperature_rows,
)
from analysis.report.headline.prediction import (
    PROFILE_ROWS,
    calibrated_comparison_rows,
    comparison_rows,
)
from analysis.report.headline.references import (
    REFERENCE_HEADLINE,
    REFERENCE_HEADLINES,
    beside_reference,
    read_reference,
    read_references,
    reference_only,
)
from analysis.report.headline.run_time import (
    error_against_run_time_rows,
)
from analysis.report.headline.tracers import (
    drag_rows,
    linearity_rows,
    window_rows,
)
from analysis.report.headline.trends import trend_rows

__all__ = [
    "AGREE",
    "ANALYSIS_SETTINGS",
    "CERTIFIED",
    "DISAGREE",
    "GRANULAR_TEMPERATURE_DEFINITION",
    "INCONCLUSIVE",
    "INSUFFICIENT",
    "NOT_CERTIFIED",
    "NOT_SIMULATED",
    "PROFILE_ROWS",
    "REFERENCE_HEADLINE",
    "REFERENCE_HEADLINES",
    "beside_reference",
    "buoyancy_rows",
    "certification_rows",
    "calibrated_comparison_rows",
    "comparison_rows",
    "diffusivity_rows",
    "drag_rows",
    "error_against_run_time_rows",
    "headline_rows",
    "left_out_reason",
    "linearity_rows",
    "not_measured_line",
    "one_sided_note",
    "one_sided_temperature_ratio",
    "packing_rows",
    "read_reference",
    "read_references",
    "reference_only",
    "rheology_packing_fraction",
    "rheology_rows",
    "segregation_rows",
    "sign_verdict",
    "split_measured",
    "temperature_case_rows",
    "temperature_rows",
    "trend_rows",
    "verdict",
    "window_rows",
]


def headline_rows(coefficients, settings, fields, buoyancy=None, drag=None, diffusivity=None,
                  temperatures=None, segregation=None, comparisons=(), error_against_run_time=None,
                  rheology=None, calibrated_comparisons=(), sweeps=None) -> list[dict]:
    rows = []
    rows += rheology_rows(rheology)
    rows += buoyancy_rows(buoyancy)
    rows += certification_rows(fields)
    rows += drag_rows(coefficients, drag)
    rows += diffusivity_rows(diffusivity)
    rows += packing_rows(fields, settings)
    rows += temperature_rows(temperatures)
    rows += temperature_case_rows(temperatures)
    rows += segregation_rows(segregation)
    rows += trend_rows(fields, temperatures, settings, sweeps)
    rows += comparison_rows(comparisons)
    rows += calibrated_comparison_rows(calibrated_comparisons)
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
