"""What a flow profile's disagreement between the predictor and the DEM is made of (§4.3,
figs 15–16; issue 33, point 4: "for each disagreement, its measured reason").

The predictor's v_x, γ̇ and φ are compared with the DEM's over the bulk bins y₀ … y_n
(:mod:`analysis.comparison.steady`).  A row that disagrees (RMS/σ > 2) is explained here from
the same comparison file, without new fits:

* **v_x, split at the bulk's lowest bin.**  With Δv(y) = v_DEM(y) − v_model(y) and
  γ̇ = dv_x/dy,

      Δv(y_n) = Δv(y₀) + [Δv(y_n) − Δv(y₀)],     Δv(y_n) − Δv(y₀) ≈ ∫_{y₀}^{y_n} Δγ̇ dy,

  so the miss at the top of the bulk is what the layer below the bulk hands up (the base
  layer, y < y₀: Δv(y₀)) plus what the bulk's own shear rate adds.  Each part is judged
  against its error, σ₀ at y₀ and (σ₀² + σ_n²)^½ for the change (σ² = σ_DEM² + σ_model²
  per bin, the bins taken as independent).  Beside it, the shift of the model's no-slip
  plane that fits best (``velocity_offset``, :func:`analysis.comparison.steady.fit_velocity_offset`)
  and its χ²/ν: ≤ 2 means that a shift alone reproduces the DEM's v_x (the shape agrees).
* **γ̇ and φ**: the mean difference over the bulk with its error (independent bins), and the
  RMS/σ in the lower, middle and upper third of the bulk, which says where the miss lies (the
  base layer, the mixing zone, the surface layer).
* **f by composition** (the f(y) and heavy centre-of-mass rows,
  :func:`analysis.comparison.steady.disagreement_reason`): the RMS/σ of the f miss in the
  same three groups, which says whether the profiles differ in the mixed zone or in the
  nearly pure layers' tails.  (On the committed mixtures the calibrated f agrees in the
  mixed zone, RMS/σ 0.7–1.8, in every certified one; its misses lie in the pure layers.)
* **γ̇ and φ by composition**: the bulk bins grouped by the DEM's heavy fraction into the pure
  heavy layer (f ≥ 0.9), the mixed zone (0.1 < f < 0.9, :mod:`analysis.fields.mixed_zone`)
  and the pure light layer (f ≤ 0.1), and in each the relative miss r = (DEM − model)/model
  averaged with weights 1/σ_r² (σ_r = σ/model), error (Σ 1/σ_r²)^-½.  A pure layer is locally
  one species, where the local μ(I) with ρ_mix reduces to the base flows' rheology; a miss
  that only the mixed zone shows is a property of the mixture, not of the fit.  (On the
  committed m_H 3 mixtures at 24–26° the mixed zone shears 4–17 % faster than the fitted
  μ(I) gives, faster than either pure layer of the same mixture (−5.8 … +9.6 %); at m_H 2
  the mixed zone agrees, −0.3 ± 0.9 %, and at m_H 1.5 it is 2.0 ± 0.6 % slower;
  docs/known_discrepancies.md.)

The words are built from the numbers alone, so the same comparison always gives the same
reason; the thresholds are the headline's (|z| ≥ 2 for a part, χ²/ν ≤ 2 for a shift).
"""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

from analysis.fields.mixed_zone import MIXED_HIGH, MIXED_LOW

#: |z| from which a part of a miss counts, and the χ²/ν up to which a shift explains v_x
PART_Z = 2.0
SHIFT_CHI2 = 2.0
#: the flow profiles explained here, with their symbols
EXPLAINED = {"velocity_x": "v_x", "shear_rate": "γ̇", "packing_fraction": "φ"}


def _bulk_bins(comparison: xr.Dataset, name: str):
    """(kept, DEM, model, σ) of ``name`` on every bin, ``kept`` the bulk bins with finite
    values and σ > 0 (σ² = σ_DEM² + σ_model²)."""
    bulk = comparison["in_bulk"].values.astype(bool)
    dem = comparison[f"dem_{name}"].values
    model = comparison[f"predicted_{name}"].values
    sigma = np.hypot(np.nan_to_num(comparison[f"dem_{name}_stderr"].values),
                     np.nan_to_num(comparison[f"predicted_{name}_stderr"].values))
    return bulk & np.isfinite(dem) & np.isfinite(model) & (sigma > 0), dem, model, sigma


def _bulk_profile(comparison: xr.Dataset, name: str):
    """(y, Δ = DEM − model, σ, model) over the bulk bins with finite values."""
    keep, dem, model, sigma = _bulk_bins(comparison, name)
    y = comparison["y"].values
    return y[keep], (dem - model)[keep], sigma[keep], model[keep]


def velocity_parts(comparison: xr.Dataset) -> dict:
    """The v_x miss split at the bulk's lowest bin: ``base`` = Δv(y₀) and ``bulk`` =
    Δv(y_n) − Δv(y₀), each with its error and z, plus y₀, y_n and the relative miss at y₀."""
    y, delta, sigma, model = _bulk_profile(comparison, "velocity_x")
    if y.size < 2:
        return {}
    base, base_err = float(delta[0]), float(sigma[0])
    bulk, bulk_err = float(delta[-1] - delta[0]), float(math.hypot(sigma[0], sigma[-1]))
    return {"lowest": float(y[0]), "highest": float(y[-1]),
            "base": base, "base_stderr": base_err, "base_z": base / base_err,
            "base_relative": base / float(model[0]) if model[0] else math.nan,
            "bulk": bulk, "bulk_stderr": bulk_err, "bulk_z": bulk / bulk_err}


def thirds(comparison: xr.Dataset, name: str) -> dict:
    """Mean Δ over the bulk with its error (independent bins) and the RMS/σ of the lower,
    middle and upper third of the bulk bins."""
    y, delta, sigma, _ = _bulk_profile(comparison, name)
    if y.size < 3:
        return {}
    z = delta / sigma
    parts = np.array_split(np.arange(y.size), 3)
    return {"mean": float(delta.mean()), "mean_stderr": float(np.sqrt(np.sum(sigma ** 2)) / y.size),
            "thirds": tuple(float(np.sqrt(np.mean(z[i] ** 2))) for i in parts),
            "edges": tuple((float(y[i[0]]), float(y[i[-1]])) for i in parts)}


#: the composition groups of :func:`by_composition`, by the DEM's heavy fraction f
COMPOSITION_GROUPS = (("pure heavy layer", f"f ≥ {MIXED_HIGH:g}"),
                      ("mixed zone", f"{MIXED_LOW:g} < f < {MIXED_HIGH:g}"),
                      ("pure light layer", f"f ≤ {MIXED_LOW:g}"))


def composition_members(f) -> tuple[np.ndarray, ...]:
    """Masks of the heavy fractions ``f`` in each group of :data:`COMPOSITION_GROUPS`, in
    its order (NaN in none)."""
    f = np.asarray(f, dtype=float)
    return f >= MIXED_HIGH, (f > MIXED_LOW) & (f < MIXED_HIGH), f <= MIXED_LOW


def by_composition(comparison: xr.Dataset, name: str) -> dict:
    """The relative miss (DEM − model)/model of ``name`` over the bulk bins of each composition
    group (module docstring): {group: (mean, error, number of bins)}, the groups without a bin
    left out; empty where the comparison holds no heavy fraction."""
    if "dem_heavy_fraction" not in comparison:
        return {}
    keep, dem, model, sigma = _bulk_bins(comparison, name)
    f = comparison["dem_heavy_fraction"].values
    with np.errstate(invalid="ignore", divide="ignore"):
        relative, relative_sigma = (dem - model) / model, sigma / np.abs(model)
    usable = keep & np.isfinite(f) & np.isfinite(relative) & (relative_sigma > 0)
    out = {}
    for (group, _), member in zip(COMPOSITION_GROUPS, composition_members(f)):
        pick = usable & member
        if pick.any():
            weight = 1.0 / relative_sigma[pick] ** 2
            out[group] = (float(np.sum(weight * relative[pick]) / np.sum(weight)),
                          float(1.0 / np.sqrt(np.sum(weight))), int(pick.sum()))
    return out


def normalised_by_composition(comparison: xr.Dataset, name: str) -> dict:
    """The RMS/σ of the predictor's miss in ``name`` over the bulk bins of each composition
    group (σ² = σ_DEM² + σ_model² per bin, as the row's own RMS/σ): {group: (RMS/σ, number
    of bins)}, the groups without a bin left out; empty without a heavy fraction.  Used for
    f(y) itself, whose misses are absolute: the nearly pure layers' f is bounded by 0 and 1,
    and the DEM's error there is the least tested (docs/known_discrepancies.md)."""
    if "dem_heavy_fraction" not in comparison or f"dem_{name}" not in comparison:
        return {}
    keep, dem, model, sigma = _bulk_bins(comparison, name)
    keep &= np.nan_to_num(comparison[f"dem_{name}_stderr"].values) > 0  # as the row's RMS/σ
    f = comparison["dem_heavy_fraction"].values
    z = (dem - model) / np.where(keep, sigma, np.inf)
    out = {}
    for (group, _), member in zip(COMPOSITION_GROUPS, composition_members(f)):
        pick = keep & member
        if pick.any():
            out[group] = (float(np.sqrt(np.mean(z[pick] ** 2))), int(pick.sum()))
    return out


def composition_spread(comparison: xr.Dataset, name: str, symbol: str) -> str:
    """Words for :func:`normalised_by_composition`: each group's RMS/σ and the groups above
    2 ("" without groups)."""
    groups = normalised_by_composition(comparison, name)
    if not groups:
        return ""
    spans = ", ".join(f"{group} ({rule}, {groups[group][1]} bins) {groups[group][0]:.2g}"
                      for group, rule in COMPOSITION_GROUPS if group in groups)
    large = [group for group, _ in COMPOSITION_GROUPS if group in groups and groups[group][0] > PART_Z]
    return (f"{symbol} RMS/σ by composition: {spans}; the miss lies "
            + (" and ".join(f"in the {group}" for group in large) if large
               else "in no group alone (none above RMS/σ 2)"))


def _composition(groups: dict) -> str:
    if not groups:
        return ""
    spans = ", ".join(f"{group} ({rule}, {groups[group][2]} bins) {100 * groups[group][0]:+.1f} ± "
                      f"{100 * groups[group][1]:.1f} %"
                      for group, rule in COMPOSITION_GROUPS if group in groups)
    large = [group for group, _ in COMPOSITION_GROUPS
             if group in groups and abs(groups[group][0]) >= PART_Z * groups[group][1]]
    return (f"; relative to the model by composition: {spans}; beyond 2σ in "
            + (" and ".join(f"the {group}" for group in large) if large else "none of them"))


def _where(parts: dict) -> str:
    names = ("lower", "middle", "upper")
    rms = parts["thirds"]
    spans = ", ".join(f"{n} third (y {a:g}–{b:g} d) {r:.2g}"
                      for n, (a, b), r in zip(names, parts["edges"], rms))
    large = [n for n, r in zip(names, rms) if r > PART_Z]
    where = ("in every third" if len(large) == 3 else
             "in the " + " and ".join(large) + " third" + ("s" if len(large) > 1 else "")
             if large else "spread over the bulk (no third above RMS/σ 2)")
    return f"RMS/σ by thirds of the bulk: {spans}; the miss lies {where}"


def _side(value: float, faster: str, slower: str) -> str:
    return faster if value > 0 else slower


def flow_disagreement_reason(comparison: xr.Dataset, name: str) -> str:
    """The measured make-up of the predictor's miss in the flow profile ``name``
    (``velocity_x``, ``shear_rate`` or ``packing_fraction``) against the DEM: see the module
    docstring.  Empty where the comparison lacks the profile."""
    if name not in EXPLAINED or f"dem_{name}" not in comparison:
        return ""
    units = _units(comparison, name)
    if name == "velocity_x":
        parts = velocity_parts(comparison)
        if not parts:
            return ""
        share = [label for label, z in (("the base layer", parts["base_z"]),
                                        ("the bulk shear rate", parts["bulk_z"])) if abs(z) >= PART_Z]
        text = (f"at the bulk's lowest bin (y = {parts['lowest']:g} d) the DEM's v_x is "
                f"{abs(parts['base']):.3g} ± {parts['base_stderr']:.2g}{units} "
                f"{_side(parts['base'], 'faster', 'slower')} than the model's "
                f"({100 * parts['base_relative']:+.1f} %, z {parts['base_z']:+.1f}: handed up by the base "
                f"layer below it); across the bulk to y = {parts['highest']:g} d the difference changes by "
                f"{parts['bulk']:+.3g} ± {parts['bulk_stderr']:.2g}{units} (z {parts['bulk_z']:+.1f}: "
                "the bulk shear rate's share, ∫ Δγ̇ dy); so the miss comes from "
                + (" and ".join(share) if share else "neither part alone (each within 2σ)"))
        if "velocity_offset" in comparison:
            delta, chi2 = float(comparison["velocity_offset"]), float(comparison["velocity_offset_chi2_reduced"])
            if math.isfinite(delta) and math.isfinite(chi2):
                text += (f"; moving the model's no-slip plane by δ = {delta:.2f} ± "
                         f"{float(comparison['velocity_offset_stderr']):.2f} d leaves χ²/ν = {chi2:.3g}"
                         + (": a shift alone reproduces the DEM's v_x (the shape agrees)"
                            if chi2 <= SHIFT_CHI2 else ": a shift alone does not explain it"))
        return text
    parts = thirds(comparison, name)
    if not parts:
        return ""
    symbol = EXPLAINED[name]
    sense = ("faster" if name == "shear_rate" else "denser", "slower" if name == "shear_rate" else "looser")
    mean_z = parts["mean"] / parts["mean_stderr"] if parts["mean_stderr"] > 0 else math.nan
    return (f"the DEM's {symbol} is on average {abs(parts['mean']):.3g} ± {parts['mean_stderr']:.2g}{units} "
            f"{_side(parts['mean'], *sense)} than the model's over the bulk (z {mean_z:+.1f}); "
            + _where(parts) + _composition(by_composition(comparison, name)))


def variable_units(comparison: xr.Dataset, name: str) -> str:
    """The units of a compared variable as a reader writes them: "" for a dimensionless one
    (CF's "1") or where the comparison does not say."""
    if "variable_units" not in comparison or "variable" not in comparison.coords:
        return ""
    variables = [str(v) for v in comparison["variable"].values]
    if name not in variables:
        return ""
    units = str(comparison["variable_units"].values[variables.index(name)])
    return "" if units == "1" else units


def _units(comparison: xr.Dataset, name: str) -> str:
    units = variable_units(comparison, name)
    return f" {units}" if units else ""
