"""Headline rows of the paper's statements on how a mixture changes along its sweeps (§4.2,
figs 6, 9, 10, 11; §5), each the slope of a bulk observable through the certified mixtures
of the sweep (:mod:`analysis.fits.sweep_trends`) with a verdict: a rise or fall agrees where
the slope has the paper's sign by more than 2σ and disagrees where it has the other sign by
more than 2σ; "unchanged" agrees where the slope is within 2σ of zero (a weak test where
the errors are large: the note gives the slope's relative size)."""

from __future__ import annotations

import math

from analysis.core.formatting import plus_minus
from analysis.fields.finished_cases import is_steady
from analysis.fits.sweep_trends import OBSERVABLES, case_observables, trend
from analysis.report.headline.common import (
    AGREE,
    DISAGREE,
    INSUFFICIENT,
    _row,
    sign_verdict,
)
from analysis.report.sweeps import sweep_groups

#: the paper's statements: (sweep attribute, observable, sign: +1 rises, -1 falls, 0
#: unchanged, where, the paper's words)
STATEMENTS = (
    ("theta_deg", "mixed_zone_thickness", +1, "fig 6c", "the thickness of the mixed region increases with the inclination angle"),
    ("theta_deg", "packing_fraction", -1, "fig 6, §5", "the solids fraction decreases with the inclination angle"),
    ("theta_deg", "diffusivity", +1, "fig 8, §5", "an increase in the mean velocity and diffusivity"),
    ("theta_deg", "effective_temperature", +1, "fig 9", "the effective temperature of the layer increases with increasing inclination angle"),
    ("mass_ratio", "mixed_zone_thickness", -1, "fig 10", "the segregation of the mixture becomes more pronounced with increasing mass difference"),
    ("mass_ratio", "viscosity", +1, "fig 10", "the viscosity of the layer increases with the mass ratio"),
    ("mass_ratio", "diffusivity", 0, "fig 10", "the diffusivity of the particles is almost equal for all the mass ratios"),
    ("mass_ratio", "packing_fraction", 0, "§5", "increasing the mass ratio did not affect the packing fraction"),
    ("mass_ratio", "effective_temperature", +1, "fig 11, §5", "the effective temperature increased with the mass ratio"),
)
SWEEP_NAME = {"theta_deg": "θ", "mass_ratio": "m_H"}
SIGN_WORD = {1: "rises", -1: "falls", 0: "unchanged"}


def _pm(value: float, err: float) -> str:
    """value ± error with the error to two significant digits."""
    digits = (max(0, 1 - math.floor(math.log10(err))) if math.isfinite(err) and err > 0 else 3)
    return plus_minus(value, err, min(digits, 8))


def trend_rows(fields, temperatures, settings, sweeps) -> list[dict]:
    """One row per statement of :data:`STATEMENTS` (insufficient data with fewer than two
    certified mixtures of the sweep that have the observable)."""
    if not sweeps:
        return []
    mixtures = [ds for ds in fields if ds.attrs.get("study") == "mixture" and is_steady(ds)]
    groups = sweep_groups(mixtures, sweeps)
    cache = {}
    rows = []
    for attr, name, sign, where, words in STATEMENTS:
        points, labels = [], []
        for ds in groups.get(attr, []):
            case = str(ds.attrs.get("case", ""))
            if case not in cache:
                cache[case] = case_observables(ds, temperatures, settings.bulk_exclusion,
                                               settings.surface_ratio)
            value, err = cache[case][name]
            if math.isfinite(value) and math.isfinite(err):
                points.append((float(ds.attrs[attr]), value, err))
                labels.append(f"{SWEEP_NAME[attr]} {float(ds.attrs[attr]):g}: "
                              f"{_pm(value, err)}")
        quantity = f"{OBSERVABLES[name].split(',')[0]} along the {SWEEP_NAME[attr]} sweep"
        paper_text = f"{SIGN_WORD[sign]} ({where}: \"{words}\")"
        key = f"trend/{attr}/{name}"
        if len(points) < 2:
            rows.append(_row(quantity, paper_text, f"{len(points)} certified mixture(s)",
                             INSUFFICIENT, "a trend needs two certified mixtures of the sweep",
                             "§4.2, §5", key))
            continue
        line = trend(points)
        slope, err = line.slope, line.slope_stderr
        mean = sum(p[1] for p in points) / len(points)
        if sign:
            v = sign_verdict(slope, err, sign)
        elif math.isfinite(slope) and math.isfinite(err):
            v = AGREE if abs(slope) <= 2 * err else DISAGREE
        else:
            v = INSUFFICIENT
        span = max(p[0] for p in points) - min(p[0] for p in points)
        note = (f"slope {_pm(slope, err)} per unit of {SWEEP_NAME[attr]} "
                f"({slope * span / mean:+.1%} of the mean over the sweep); " + "; ".join(labels)
                + "; bulk-mean errors treat the bins as independent")
        rows.append(_row(quantity, paper_text, f"slope {_pm(slope, err)}", v, note,
                         "§4.2, §5", key))
    return rows
