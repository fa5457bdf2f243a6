"""Diffusivity against shear rate: the slope b of D = b γ̇ (eq. 3.31, §4.2, fig 12).

Savage's scaling D = b γ̇ d² (3.24) is tested by pooling, from every steady mixture (and base)
case of a scene, the bulk bins (see :mod:`analysis.fields.bulk_region`) of both species: one point
(γ̇, D_s) per bin and species s with a diffusivity, where the species' number fraction
exceeds ``heavy_fraction_limit`` (a D from one or two particles of a
species is noise; D_H is undefined where there are no heavy particles).  b is the weighted least-squares slope through the origin with errors
in both coordinates (:func:`analysis.fits.regression.fit_proportional`), and its standard error
the delete-one-block jackknife of the whole fit (:mod:`analysis.fits.resampling`; the fit's own
Birge-inflated error is kept as ``b_stderr_fit``).

Two fits of b are made (§4.2, fig 12):

* the **paper's subset** (the headline b): the steady 50:50 mixtures at θ = 25° with
  1.5 ≤ m_H ≤ 3, the cases of fig 12 from which the paper's b = 0.041 comes
  (:func:`in_paper_subset`; the limits are ``paper.DIFFUSIVITY_SLOPE_*``);
* the **pooled** fit: every steady mixture and every steady base flow of the paper's
  friction μp = 0.5 (``paper.FRICTION``).  Base flows of another friction (table 4) are
  never pooled: b is a property of the μp = 0.5 material the predictor models.

The predictor uses the subset b where the scene has such cases, else the pooled b (see
:mod:`analysis.fits.coefficients`), as the paper used its fig-12 value.  Each case left out of a
fit is listed with its reason (``excluded_cases``: not steady, friction, no bulk bin with a
diffusivity; ``paper_subset_excluded_cases``: outside θ, m_H or f_T of fig 12).

The paper also states that D_H = D_L except at the steepest inclinations (fig 8);
:func:`species_comparison` fits D_H = k D_L over the bins where both are defined (k = 1
expected).

Pitfall: D is the y self-diffusivity of particles grouped by their *starting* bin (fig 7),
while γ̇ is the local shear rate of that bin; near the base and the free surface the two
differ in nature, which is why those bins are excluded.
"""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

from analysis.core import paper
from analysis.core.variables import describe
from analysis.fields.bulk_region import bulk_limits
from analysis.fields.finished_cases import AnalysisSettings, is_steady, steady_state_status
from analysis.fields.steady_state import ONE_SIDED
from analysis.fits.regression import fit_proportional
from analysis.fits.resampling import jackknife_stderr, leave_one_block_out

#: the analysis settings (:class:`analysis.fields.finished_cases.AnalysisSettings`) that
#: diffusivity_fit_dataset reads, its callees' included: what its rule passes
ANALYSIS_SETTINGS = ("bulk_exclusion", "surface_ratio", "heavy_fraction_limit", "error_floor")

#: per-point columns of the pooled (shear rate, D) points (metadata: analysis.core.variables)
_POINT_COLUMNS = ("shear_rate", "shear_rate_stderr", "diffusivity", "diffusivity_stderr", "y",
                  "theta_deg", "mass_ratio", "heavy_fraction_total", "heavy_fraction", "friction")

#: tolerance on θ (degrees), m_H and f_T when matching the cases of fig 12
_PARAMETER_TOLERANCE = 1e-6


def in_paper_subset(study: str, theta_deg: float, mass_ratio: float, heavy_fraction_total: float) -> bool:
    """True for a case of the kind that gives the paper's b = 0.041 (§4.2, fig 12 caption):
    a mixture at θ = 25°, 1.5 ≤ m_H ≤ 3, 50:50 (f_T = 0.5)."""
    low, high = paper.DIFFUSIVITY_SLOPE_MASS_RATIOS.value
    tol = _PARAMETER_TOLERANCE
    return (study == "mixture"
            and abs(theta_deg - paper.DIFFUSIVITY_SLOPE_INCLINATION.value) <= tol
            and low - tol <= mass_ratio <= high + tol
            and abs(heavy_fraction_total - paper.DIFFUSIVITY_SLOPE_HEAVY_FRACTION.value) <= tol)


def paper_subset_description() -> str:
    """The cases of the paper's b in words (for notes and attributes)."""
    low, high = paper.DIFFUSIVITY_SLOPE_MASS_RATIOS.value
    return (f"mixtures at theta = {paper.DIFFUSIVITY_SLOPE_INCLINATION.value:g} deg, m_H {low:g}-{high:g}, "
            f"f_T = {paper.DIFFUSIVITY_SLOPE_HEAVY_FRACTION.value:g} "
            f"({paper.DIFFUSIVITY_SLOPE_INCLINATION.source})")


def _left_out_reason(ds: xr.Dataset, steady_only: bool) -> str:
    """Why case ``ds`` gives no point to the pooled b fit ('' if it may)."""
    if steady_only and not is_steady(ds):
        return str(ds.attrs.get("steady_state_status"))
    friction = float(ds.attrs.get("friction", paper.FRICTION.value))
    if ds.attrs.get("study") == "base" and abs(friction - paper.FRICTION.value) > _PARAMETER_TOLERANCE:
        return f"base flow of friction mu_p = {friction:g}, not the paper's {paper.FRICTION.value:g}"
    return ""


def diffusivity_points(datasets, settings: AnalysisSettings, steady_only: bool = True) -> xr.Dataset:
    """Pooled (γ̇, D) points of the bulk bins of every steady case, both species.

    ``datasets`` are fields Datasets (base and mixture).  Non-steady cases (with
    ``steady_only=False`` they are kept), base flows of friction μp ≠ 0.5 and cases without
    a bulk bin holding a diffusivity are left out and listed with the reason in the
    ``excluded_cases`` attribute.  ``in_paper_subset`` marks the points of the paper's
    fig-12 cases; the subset's left-out cases are in ``paper_subset_excluded_cases``.
    """
    columns = {k: [] for k in _POINT_COLUMNS}
    species, cases, studies, subset = [], [], [], []
    excluded, subset_excluded = [], []
    for ds in datasets:
        reason = _left_out_reason(ds, steady_only)
        if reason:
            excluded.append(f"{ds.attrs.get('case')} ({reason})")
            continue
        case_in_subset = in_paper_subset(str(ds.attrs.get("study")), float(ds.attrs.get("theta_deg", np.nan)),
                                         float(ds.attrs.get("mass_ratio", np.nan)),
                                         float(ds.attrs.get("heavy_fraction_total", np.nan)))
        if not case_in_subset:
            subset_excluded.append(f"{ds.attrs.get('case')} (not one of the fig-12 cases)")
        n_case = 0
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
            columns["friction"].append(np.full(n, float(ds.attrs.get("friction", paper.FRICTION.value))))
            species += [name] * n
            cases += [str(ds.attrs.get("case"))] * n
            studies += [str(ds.attrs.get("study"))] * n
            subset += [int(case_in_subset)] * n
            n_case += n
        if n_case == 0:
            excluded.append(f"{ds.attrs.get('case')} (no bulk bin with a diffusivity)")
    data = {k: ("point", np.concatenate(v) if v else np.zeros(0)) for k, v in columns.items()}
    points = xr.Dataset(data)
    points["species"] = ("point", np.asarray(species, dtype=str))
    points["case"] = ("point", np.asarray(cases, dtype=str))
    points["study"] = ("point", np.asarray(studies, dtype=str))
    points["in_paper_subset"] = ("point", np.asarray(subset, dtype=int))
    points["diffusivity"].attrs["comment"] = "y self-diffusivity of the species in the bin"
    points["y"].attrs["comment"] = "bin centre"
    points.attrs.update({
        "bulk_exclusion": settings.bulk_exclusion, "surface_ratio": settings.surface_ratio,
        "excluded_cases": "; ".join(excluded),
        "paper_subset_excluded_cases": "; ".join(subset_excluded),
    })
    return describe(points)


def paper_subset(points: xr.Dataset) -> xr.Dataset:
    """The points of the paper's fig-12 cases (:func:`in_paper_subset`)."""
    return points.isel(point=np.flatnonzero(points["in_paper_subset"].values == 1))


def fit_diffusivity_slope(points: xr.Dataset, settings: AnalysisSettings):
    """b of D = b γ̇ (weighted, through the origin, errors in γ̇ and D).

    Examples
    --------
    Bins that obey Savage's scaling exactly give b back, with the error of the points:

    >>> import numpy as np, xarray as xr
    >>> from analysis.fields.finished_cases import AnalysisSettings
    >>> shear_rate = np.array([0.2, 0.4, 0.6, 0.8])
    >>> points = xr.Dataset({
    ...     "shear_rate": ("point", shear_rate), "shear_rate_stderr": ("point", np.full(4, 0.01)),
    ...     "diffusivity": ("point", 0.05 * shear_rate),
    ...     "diffusivity_stderr": ("point", np.full(4, 0.001))})
    >>> fit = fit_diffusivity_slope(points, AnalysisSettings())
    >>> round(fit.slope, 6), round(fit.slope_stderr, 4), fit.n_points
    (0.05, 0.001, 4)
    """
    return fit_proportional(points["shear_rate"].values, points["diffusivity"].values,
                            points["diffusivity_stderr"].values,
                            x_err=points["shear_rate_stderr"].values,
                            error_floor=settings.error_floor)


def jackknife_diffusivity_slope(replicates, settings: AnalysisSettings):
    """Jackknife of the b fits over the replicates (lists of fields Datasets).

    Returns a dict: ``b_stderr``, ``species_ratio_stderr``, ``b_subset_stderr`` and the
    replicate values ``b_replicates`` (pooled) and ``b_subset_replicates`` (paper's subset).
    """
    b_rep, k_rep, subset_rep = [], [], []
    for datasets in replicates:
        rep = diffusivity_points(datasets, settings)  # weights recomputed: the whole fit is resampled
        b_rep.append(fit_diffusivity_slope(rep, settings).slope)
        k_rep.append(species_comparison(rep, settings)[0].slope)
        subset_rep.append(fit_diffusivity_slope(paper_subset(rep), settings).slope)
    return {"b_stderr": jackknife_stderr(b_rep), "species_ratio_stderr": jackknife_stderr(k_rep),
            "b_subset_stderr": jackknife_stderr(subset_rep),
            "b_replicates": b_rep, "b_subset_replicates": subset_rep}


def species_comparison(points: xr.Dataset, settings: AnalysisSettings):
    """Fit D_H = k D_L over the bins where both species have a diffusivity (k = 1 expected).

    Returns the fit and the paired (D_L, D_L_err, D_H, D_H_err, case) arrays.
    """
    key = lambda i: (str(points["case"].values[i]), float(points["y"].values[i]))  # noqa: E731
    light = {key(i): i for i in np.flatnonzero(points["species"].values == "light")}
    pairs = [(light[key(i)], i) for i in np.flatnonzero(points["species"].values == "heavy")
             if key(i) in light]
    li = np.array([p[0] for p in pairs], dtype=int)
    hi = np.array([p[1] for p in pairs], dtype=int)
    d, e = points["diffusivity"].values, points["diffusivity_stderr"].values
    fit = fit_proportional(d[li], d[hi], e[hi], x_err=e[li], error_floor=settings.error_floor)
    return fit, (d[li], e[li], d[hi], e[hi], points["case"].values[hi])


def species_ratio_by_inclination(diffusivity: xr.Dataset, error_floor: float = 0.0) -> list[dict]:
    """D_H = k D_L fitted over the paired bins of each inclination (§4.2: "D_H is equal to
    D_L, except at higher inclination angles"): [{theta_deg, ratio, stderr, n_points,
    cases}] in order of θ; the error is the fit's, Birge-inflated (bins of a layer are
    correlated: it understates)."""
    if "pair_theta_deg" not in diffusivity:
        return []
    theta = diffusivity["pair_theta_deg"].values
    out = []
    for value in np.unique(theta[np.isfinite(theta)]):
        pick = theta == value
        fit = fit_proportional(diffusivity["pair_diffusivity_light"].values[pick],
                               diffusivity["pair_diffusivity_heavy"].values[pick],
                               diffusivity["pair_diffusivity_heavy_stderr"].values[pick],
                               x_err=diffusivity["pair_diffusivity_light_stderr"].values[pick],
                               error_floor=error_floor)
        out.append({"theta_deg": float(value), "ratio": fit.slope, "stderr": fit.slope_stderr,
                    "n_points": fit.n_points,
                    "cases": bins_per_case(diffusivity["pair_case"].values[pick])})
    return out


def bins_per_case(cases) -> str:
    """"case: n, case: n" of the paired bins' cases (which mixture supplies how many bins
    holding both species), in order of the cases' names; "none" without a pair.

    >>> bins_per_case(["b", "a", "b"])
    'a: 1, b: 2'
    """
    names, counts = np.unique(np.asarray(cases, dtype=str), return_counts=True)
    return ", ".join(f"{n}: {c}" for n, c in zip(names, counts)) or "none"


def diffusivity_fit_dataset(datasets, settings: AnalysisSettings, replicates=None) -> xr.Dataset:
    """Points, fit of b and the D_H–D_L comparison as one Dataset (``fits/diffusivity.nc``).

    ``replicates`` (from :func:`analysis.fits.resampling.leave_one_block_out` of the steady cases)
    give the jackknife errors; without them the fit's Birge-inflated error is reported.
    """
    points = diffusivity_points(datasets, settings)
    fit = fit_diffusivity_slope(points, settings)
    subset_points = paper_subset(points)
    subset_fit = fit_diffusivity_slope(subset_points, settings)
    ratio, (dl, dl_err, dh, dh_err, pair_cases) = species_comparison(points, settings)
    if replicates:
        jack = jackknife_diffusivity_slope(replicates, settings)
        b_err, k_err, subset_err = jack["b_stderr"], jack["species_ratio_stderr"], jack["b_subset_stderr"]
        method = f"delete-one-block jackknife over {len(replicates)} blocks"
    else:
        jack = {"b_replicates": [], "b_subset_replicates": []}
        b_err, k_err, subset_err = fit.slope_stderr, ratio.slope_stderr, subset_fit.slope_stderr
        method = "weighted fit, Birge-inflated (no block means to resample)"
    out = points.copy()
    out["b_replicate"] = ("replicate", np.asarray(jack["b_replicates"], dtype=float))
    out["b_paper_subset_replicate"] = ("replicate", np.asarray(jack["b_subset_replicates"], dtype=float))
    out["pair_diffusivity_light"] = ("pair", dl)
    out["pair_diffusivity_light_stderr"] = ("pair", dl_err)
    out["pair_diffusivity_heavy"] = ("pair", dh)
    out["pair_diffusivity_heavy_stderr"] = ("pair", dh_err)
    theta_of = dict(zip(points["case"].values.tolist(), points["theta_deg"].values.tolist()))
    out["pair_case"] = ("pair", np.asarray(pair_cases, dtype=str))
    out["pair_theta_deg"] = ("pair", np.array([theta_of[c] for c in pair_cases], dtype=float))
    flagged = diffusivity_points([ds for ds in datasets if not is_steady(ds)], settings, steady_only=False)
    one_sided = one_sided_subset_fit(datasets, settings)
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
        "b_paper_subset": subset_fit.slope, "b_paper_subset_stderr": subset_err,
        "b_paper_subset_stderr_fit": subset_fit.slope_stderr,
        "b_paper_subset_chi2_reduced": subset_fit.chi2_reduced,
        "b_paper_subset_n_points": subset_fit.n_points,
        "b_paper_subset_cases": "; ".join(sorted(set(subset_points["case"].values.tolist()))),
        "b_paper_subset_description": paper_subset_description(),
        "b_paper_subset_units": "d^2 (dimensionless: as b_units)",
        "b_pooled_description": (f"every steady mixture and every steady base flow of mu_p = "
                                 f"{paper.FRICTION.value:g}"),
        "species_ratio": ratio.slope, "species_ratio_stderr": k_err,
        "species_ratio_chi2_reduced": ratio.chi2_reduced, "species_ratio_n_points": ratio.n_points,
        "species_ratio_description": "k of D_H = k D_L over bins with both species (paper: 1)",
        "species_ratio_bins_per_case": bins_per_case(pair_cases),
        "error_floor": settings.error_floor,
        **one_sided,
    })
    return describe(out)


def one_sided_subset_fit(datasets, settings: AnalysisSettings) -> dict:
    """b on the paper's subset from the mixtures that ended ``steady_one_sided`` (their
    bracket starts did not agree by the longest equilibration: each start steady on its own,
    the two not shown to be the same state), never pooled with the certified fits: the
    ``b_paper_subset_one_sided*`` attributes (NaN without such a case), its error the
    delete-one-block jackknife over those cases."""
    cases = [ds for ds in datasets if steady_state_status(ds) == ONE_SIDED
             and in_paper_subset(str(ds.attrs.get("study")), float(ds.attrs.get("theta_deg", np.nan)),
                                 float(ds.attrs.get("mass_ratio", np.nan)),
                                 float(ds.attrs.get("heavy_fraction_total", np.nan)))]
    names = "; ".join(sorted(str(ds.attrs.get("case")) for ds in cases))
    empty = {"b_paper_subset_one_sided": math.nan, "b_paper_subset_one_sided_stderr": math.nan,
             "b_paper_subset_one_sided_n_points": 0, "b_paper_subset_one_sided_cases": names}
    if not cases:
        return empty
    points = diffusivity_points(cases, settings, steady_only=False)
    if points.sizes["point"] < 2:
        return empty
    fit = fit_diffusivity_slope(points, settings)
    replicates = leave_one_block_out(cases)
    err = fit.slope_stderr if replicates is None else jackknife_stderr(
        [fit_diffusivity_slope(diffusivity_points(r, settings, steady_only=False), settings).slope
         for r in replicates])
    return {"b_paper_subset_one_sided": fit.slope, "b_paper_subset_one_sided_stderr": err,
            "b_paper_subset_one_sided_n_points": fit.n_points, "b_paper_subset_one_sided_cases": names}
