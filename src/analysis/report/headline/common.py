"""What every headline row shares: the verdicts, the row, the notes of a mixture that is not certified."""

from __future__ import annotations

import math

from analysis.core.formatting import is_finite_number
from analysis.fields.steady_state import ONE_SIDED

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
GRANULAR_TEMPERATURE_DEFINITION = (
    "T_K = ½[f m_H u_H² + (1 − f) u_L²] (eq. 4.1) with u² the mean square of the full "
    "3-component fluctuation velocity: §4.2 calls u_H, u_L 'the root mean square (r.m.s.) "
    "fluctuation velocities' of the particles, and ½ m u² is then their fluctuation kinetic "
    "energy; per component (u² averaged over x, y, z) T_K would be 3 times smaller and T_E/T_K "
    "3 times larger")
#: T_E/T_K with T_K per component over T_E/T_K with the 3-component T_K of eq. 4.1
PER_COMPONENT_FACTOR = 3.0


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
