"""Diffusivity against shear rate: the slope b of D = b γ̇ (eq. 3.31, §4.2, fig 12).

Savage's scaling D = b γ̇ d² (3.24) is tested by pooling, from every steady mixture (and base)
case of a scene, the bulk bins (see :mod:`analysis.bulk_region`) of both species: one point
(γ̇, D_s) per bin and species s with a diffusivity, where the species' number fraction
exceeds ``heavy_fraction_limit`` (a D from one or two particles of a
species is noise; D_H is undefined where there are no heavy particles).  b is the weighted least-squares slope through the origin with errors
in both coordinates (:func:`analysis.regression.fit_proportional`), and its standard error
the delete-one-block jackknife of the whole fit (:mod:`analysis.resampling`; the fit's own
Birge-inflated error is kept as ``b_stderr_fit``).  Paper: b = 0.041 from m_H = 1.5, 2 and 3
at θ = 25°.

The paper also states that D_H = D_L except at the steepest inclinations (fig 8);
:func:`species_comparison` fits D_H = k D_L over the bins where both are defined (k = 1
expected).

Pitfall: D is the y self-diffusivity of particles grouped by their *starting* bin (fig 7),
while γ̇ is the local shear rate of that bin; near the base and the free surface the two
differ in nature, which is why those bins are excluded.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from .bulk_region import bulk_limits
from .finished_cases import AnalysisSettings, is_steady
from .regression import fit_proportional
from .report import paper
from .resampling import jackknife_stderr
from .variables import describe

#: per-point columns of the pooled (shear rate, D) points (metadata: analysis.variables)
_POINT_COLUMNS = ("shear_rate", "shear_rate_stderr", "diffusivity", "diffusivity_stderr", "y",
                  "theta_deg", "mass_ratio", "heavy_fraction_total", "heavy_fraction")


def diffusivity_points(datasets, settings: AnalysisSettings, steady_only: bool = True) -> xr.Dataset:
    """Pooled (γ̇, D) points of the bulk bins of every steady case, both species.

    ``datasets`` are fields Datasets (base and mixture).  Non-steady cases are skipped and
    listed in the ``excluded_cases`` attribute (with ``steady_only=False`` they are kept).
    """
    columns = {k: [] for k in _POINT_COLUMNS}
    species, cases, studies = [], [], []
    excluded = []
    for ds in datasets:
        if steady_only and not is_steady(ds):
            excluded.append(f"{ds.attrs.get('case')} ({ds.attrs.get('steady_state_status')})")
            continue
        lower, upper = bulk_limits(ds, settings.bulk_exclusion, settings.surface_ratio)
        y = ds["y"].values
        in_bulk = (y >= lower) & (y <= upper)
        for name in ("heavy", "light"):
            key = f"diffusivity_{name}"
            if key not in ds:
                continue
            d = ds[key].values
            f = np.nan_to_num(ds["heavy_fraction"].values)
            share = f if name == "heavy" else 1.0 - f
            # a species' D needs that species in the bin (share above the limit)
            keep = (in_bulk & np.isfinite(d) & np.isfinite(ds["shear_rate"].values)
                    & (share > settings.heavy_fraction_limit))
            n = int(keep.sum())
            columns["shear_rate"].append(ds["shear_rate"].values[keep])
            columns["shear_rate_stderr"].append(ds["shear_rate_stderr"].values[keep])
            columns["diffusivity"].append(d[keep])
            columns["diffusivity_stderr"].append(ds[f"{key}_stderr"].values[keep])
            columns["y"].append(y[keep])
            columns["heavy_fraction"].append(ds["heavy_fraction"].values[keep])
            for attr in ("theta_deg", "mass_ratio", "heavy_fraction_total"):
                columns[attr].append(np.full(n, float(ds.attrs.get(attr, np.nan))))
            species += [name] * n
            cases += [str(ds.attrs.get("case"))] * n
            studies += [str(ds.attrs.get("study"))] * n
    data = {k: ("point", np.concatenate(v) if v else np.zeros(0)) for k, v in columns.items()}
    points = xr.Dataset(data)
    points["species"] = ("point", np.asarray(species, dtype=str))
    points["case"] = ("point", np.asarray(cases, dtype=str))
    points["study"] = ("point", np.asarray(studies, dtype=str))
    points["diffusivity"].attrs["comment"] = "y self-diffusivity of the species in the bin"
    points["y"].attrs["comment"] = "bin centre"
    points.attrs.update({
        "bulk_exclusion": settings.bulk_exclusion, "surface_ratio": settings.surface_ratio,
        "excluded_cases": "; ".join(excluded),
    })
    return describe(points)


def fit_diffusivity_slope(points: xr.Dataset, settings: AnalysisSettings):
    """b of D = b γ̇ (weighted, through the origin, errors in γ̇ and D)."""
    return fit_proportional(points["shear_rate"].values, points["diffusivity"].values,
                            points["diffusivity_stderr"].values,
                            x_err=points["shear_rate_stderr"].values,
                            error_floor=settings.error_floor)


def jackknife_diffusivity_slope(replicates, settings: AnalysisSettings):
    """(b, species ratio) jackknife errors over the replicates (lists of fields Datasets)."""
    b_rep, k_rep = [], []
    for datasets in replicates:
        rep = diffusivity_points(datasets, settings)  # weights recomputed: the whole fit is resampled
        b_rep.append(fit_diffusivity_slope(rep, settings).slope)
        k_rep.append(species_comparison(rep, settings)[0].slope)
    return jackknife_stderr(b_rep), jackknife_stderr(k_rep), b_rep


def species_comparison(points: xr.Dataset, settings: AnalysisSettings):
    """Fit D_H = k D_L over the bins where both species have a diffusivity (k = 1 expected).

    Returns the fit and the paired (D_L, D_L_err, D_H, D_H_err) arrays.
    """
    key = lambda i: (str(points["case"].values[i]), float(points["y"].values[i]))  # noqa: E731
    light = {key(i): i for i in np.flatnonzero(points["species"].values == "light")}
    pairs = [(light[key(i)], i) for i in np.flatnonzero(points["species"].values == "heavy")
             if key(i) in light]
    li = np.array([p[0] for p in pairs], dtype=int)
    hi = np.array([p[1] for p in pairs], dtype=int)
    d, e = points["diffusivity"].values, points["diffusivity_stderr"].values
    fit = fit_proportional(d[li], d[hi], e[hi], x_err=e[li], error_floor=settings.error_floor)
    return fit, (d[li], e[li], d[hi], e[hi])


def diffusivity_fit_dataset(datasets, settings: AnalysisSettings, replicates=None) -> xr.Dataset:
    """Points, fit of b and the D_H–D_L comparison as one Dataset (``fits/diffusivity.nc``).

    ``replicates`` (from :func:`analysis.resampling.leave_one_block_out` of the steady cases)
    give the jackknife errors; without them the fit's Birge-inflated error is reported.
    """
    points = diffusivity_points(datasets, settings)
    fit = fit_diffusivity_slope(points, settings)
    ratio, (dl, dl_err, dh, dh_err) = species_comparison(points, settings)
    if replicates:
        b_err, k_err, _ = jackknife_diffusivity_slope(replicates, settings)
        method = f"delete-one-block jackknife over {len(replicates)} blocks"
    else:
        b_err, k_err = fit.slope_stderr, ratio.slope_stderr
        method = "weighted fit, Birge-inflated (no block means to resample)"
    out = points.copy()
    out["pair_diffusivity_light"] = ("pair", dl)
    out["pair_diffusivity_light_stderr"] = ("pair", dl_err)
    out["pair_diffusivity_heavy"] = ("pair", dh)
    out["pair_diffusivity_heavy_stderr"] = ("pair", dh_err)
    flagged = diffusivity_points([ds for ds in datasets if not is_steady(ds)], settings, steady_only=False)
    for name in ("shear_rate", "diffusivity", "species", "case"):
        out[f"flagged_{name}"] = ("flagged_point", flagged[name].values)
    out.attrs.update({
        "title": "Diffusivity against shear rate, D = b shear_rate (eq. 3.31, section 4.2, fig 12)",
        "b": fit.slope, "b_stderr": b_err, "b_error_method": method,
        "b_stderr_fit": fit.slope_stderr,
        "b_stderr_statistical": fit.slope_stderr_statistical,
        "b_chi2_reduced": fit.chi2_reduced, "b_n_points": fit.n_points,
        "b_units": "d^2 (dimensionless: D in d (g d)^0.5, shear rate in (g/d)^0.5)",
        "paper_b": paper.DIFFUSIVITY_SLOPE.value,
        "species_ratio": ratio.slope, "species_ratio_stderr": k_err,
        "species_ratio_chi2_reduced": ratio.chi2_reduced, "species_ratio_n_points": ratio.n_points,
        "species_ratio_description": "k of D_H = k D_L over bins with both species (paper: 1)",
        "error_floor": settings.error_floor,
    })
    return describe(out)
