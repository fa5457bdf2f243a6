"""How a mixture's bulk changes along a sweep (§4.2, §5): the paper's statements as trends.

The paper states, for its θ sweep at m_H 3, f_T 0.5 (figs 6, 8, 9) and its m_H sweep at 25°
(figs 10, 11) and in its conclusions (§5): the mixed zone thickens, φ falls, D and T_E rise
with θ; with m_H the segregation sharpens (the mixed zone thins), the viscosity and T_E rise,
D and φ stay unchanged.  Each is tested here as the slope of a straight line (weighted least
squares, :func:`analysis.fits.regression.fit_line`) through the certified mixtures of the
sweep, of one bulk observable of each mixture:

* ``mixed_zone_thickness`` — :mod:`analysis.fields.mixed_zone` (0.1 < f < 0.9), only where
  both edges lie inside the layer;
* ``packing_fraction`` — mean φ of the bulk bins;
* ``diffusivity`` — mean over the bulk bins of D = f D_H + (1 − f) D_L (§4.2, the weighted
  mean the paper uses for T_E; :func:`analysis.fits.effective_temperature.mean_diffusivity`);
* ``viscosity`` — mean η = |τ_xy| / γ̇ of the bulk bins;
* ``effective_temperature`` and ``granular_temperature`` — mean T_E = c π η D (eq. 4.2) and
  T_K (eq. 4.1) of the bulk bins of the effective-temperature table.

Each bulk mean's error combines its bins' errors as independent (bins of one layer are
correlated, so this understates; the slope's error is inflated by its χ² where it has more
than two points).
"""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

from analysis.fields.bulk_region import bulk_mask, bulk_mean_packing_fraction
from analysis.fields.mixed_zone import dataset_mixed_zone
from analysis.fits.effective_temperature import mean_diffusivity
from analysis.fits.regression import LineFit, fit_line

#: the observables of :func:`case_observables`, with their long names
OBSERVABLES = {
    "mixed_zone_thickness": "thickness of the mixed zone (0.1 < f < 0.9), d",
    "packing_fraction": "bulk packing fraction φ",
    "diffusivity": "bulk diffusivity D = f D_H + (1 - f) D_L, d (g d)^½",
    "viscosity": "bulk viscosity η, m_L (g/d³)^½",
    "effective_temperature": "bulk effective temperature T_E, m_L g d",
    "granular_temperature": "bulk granular temperature T_K, m_L g d",
}


def _bulk_mean(values, errors, mask) -> tuple[float, float]:
    values, errors = np.asarray(values, float)[mask], np.asarray(errors, float)[mask]
    ok = np.isfinite(values)
    if not ok.any():
        return math.nan, math.nan
    return float(values[ok].mean()), float(np.sqrt(np.nansum(errors[ok] ** 2)) / ok.sum())


def case_observables(ds: xr.Dataset, temperatures: xr.Dataset | None, exclusion: float,
                     surface_ratio: float) -> dict[str, tuple[float, float]]:
    """{observable: (value, error)} of one mixture (its fields ``ds``; T_E and T_K from
    ``temperatures``, the effective-temperature table, where it has the case)."""
    mask = bulk_mask(ds, exclusion, surface_ratio)
    out = {"packing_fraction": bulk_mean_packing_fraction(ds, exclusion, surface_ratio)}
    zone = dataset_mixed_zone(ds)
    out["mixed_zone_thickness"] = ((zone.thickness, zone.stderr) if zone.bounded
                                   else (math.nan, math.nan))
    d, d_err = mean_diffusivity(ds)
    out["diffusivity"] = _bulk_mean(d, d_err, mask)
    out["viscosity"] = _bulk_mean(ds["viscosity"].values, ds["viscosity_stderr"].values, mask)
    case = str(ds.attrs.get("case", ""))
    if temperatures is not None and case in list(temperatures["case"].values):
        row = temperatures.sel(case=case)
        in_bulk = np.nan_to_num(row["in_bulk"].values) == 1
        for name in ("effective_temperature", "granular_temperature"):
            out[name] = _bulk_mean(row[name].values, row[f"{name}_stderr"].values, in_bulk)
    else:
        out["effective_temperature"] = out["granular_temperature"] = (math.nan, math.nan)
    return out


def trend(points: list[tuple[float, float, float]]) -> LineFit:
    """The straight line through (x, value, error) points (NaN values left out)."""
    points = [p for p in points if math.isfinite(p[1]) and math.isfinite(p[2])]
    x = np.array([p[0] for p in points], dtype=float)
    y = np.array([p[1] for p in points], dtype=float)
    err = np.array([p[2] for p in points], dtype=float)
    return fit_line(x, y, err if np.all(err > 0) else None)
