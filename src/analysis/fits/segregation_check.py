"""Test of the segregation model with measured T_E (§4.2, eq. 3.29, figs 13–14).

At steady state the segregation flux balances diffusion (3.22) and

    [f (1 − f)]⁻¹ df/dy = −(m_H − 1) cos θ / T_E                                 (3.29)

so [f(1 − f)]⁻¹ df/dy plotted against 1/T_E (T_E = cπηD from the DEM fields,
:mod:`analysis.fits.effective_temperature`) should fall on a line through the origin of slope
−(m_H − 1) cosθ, with no fitted parameter.  Per case the measured slope is fitted through the
origin (errors in both coordinates) over the bulk bins with ``heavy_fraction_limit`` < f <
1 − limit (the paper notes deviations in the tails where f → 0) and compared with the theory.

df/dy is the central difference of the binned f(y); its error is that of the production
mean measured from the equilibration segments' gradients where the fields carry it
(:mod:`analysis.fields.steady_errors`: neighbouring bins move together), else propagated from
the f errors of the two neighbouring bins (treated as independent), together with the error
of the denominator f(1 − f).

The fitted slope is proportional to the c that T_E holds (1/T_E ∝ 1/c), and c comes from one
tracer fit shared by every bin and case, so its uncertainty is a common factor, not a
per-bin error: where the temperature file carries the c of each jackknife replicate of the
tracer fit (``drag_coefficient_replicate``), the slope is refitted with each (1/T_E scaled
by c/c_j in every bin) and the jackknife error of those slopes is the slope ratio's error
from c (``slope_ratio_drag_stderr``).  ``slope_ratio_stderr`` is the statistical error of the
fit alone; ``slope_ratio_total_stderr`` both in quadrature, which the headline's verdict uses.

``drag_coefficient_implied`` = c_used / r is the c for which the mixture would lie on the
theory's line (c_used: the tracers' c(φ) averaged over the fitted bins), with the error of r
(both parts) propagated: c as the mixture itself measures it.
"""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

from analysis.core.variables import describe
from analysis.fields.finished_cases import AnalysisSettings
from analysis.fits.regression import fit_proportional
from analysis.fits.resampling import jackknife_stderr

#: the analysis settings (:class:`analysis.fields.finished_cases.AnalysisSettings`) that
#: segregation_check_dataset reads, its callees' included: what its rule passes
ANALYSIS_SETTINGS = ("error_floor", "heavy_fraction_limit")


def segregation_gradient(y, f, f_err, gradient_err=None):
    """g = [f(1 − f)]⁻¹ df/dy and its error, per bin (NaN where f ∈ {0, 1}); the error of
    df/dy is ``gradient_err`` where given and finite (measured with the correlation between
    bins, :mod:`analysis.fields.steady_errors`), else propagated from the neighbours' f
    errors as independent."""
    y, f, f_err = (np.asarray(a, dtype=float) for a in (y, f, f_err))
    dfdy = np.gradient(f, y)
    var = np.full_like(f, np.nan)
    var[1:-1] = (f_err[2:] ** 2 + f_err[:-2] ** 2) / (y[2:] - y[:-2]) ** 2
    var[0] = (f_err[1] ** 2 + f_err[0] ** 2) / (y[1] - y[0]) ** 2
    var[-1] = (f_err[-1] ** 2 + f_err[-2] ** 2) / (y[-1] - y[-2]) ** 2
    if gradient_err is not None:
        measured = np.asarray(gradient_err, dtype=float)
        var = np.where(np.isfinite(measured), measured**2, var)
    with np.errstate(invalid="ignore", divide="ignore"):
        q = f * (1 - f)
        g = dfdy / q
        g_err = np.sqrt(var / q**2 + (g * (1 - 2 * f) / q * f_err) ** 2)
        g = np.where(q > 0, g, np.nan)
    return g, np.where(q > 0, g_err, np.nan)


def case_check(profile: xr.Dataset, settings: AnalysisSettings) -> xr.Dataset:
    """Points and fit of one case from its temperature profile (one ``case`` of
    ``effective_temperature.nc``)."""
    y = profile["y"].values
    f, f_err = profile["heavy_fraction"].values, profile["heavy_fraction_stderr"].values
    g, g_err = segregation_gradient(y, f, f_err, profile["heavy_fraction_gradient_stderr"].values
                                    if "heavy_fraction_gradient_stderr" in profile else None)
    t_e, t_e_err = profile["effective_temperature"].values, profile["effective_temperature_stderr"].values
    with np.errstate(invalid="ignore", divide="ignore"):
        x = np.where(t_e > 0, 1.0 / t_e, np.nan)
        x_err = t_e_err / t_e**2
    lim = settings.heavy_fraction_limit
    used = ((np.nan_to_num(profile["in_bulk"].values) == 1) & (f > lim) & (f < 1 - lim)
            & np.isfinite(g) & np.isfinite(x))
    theta = float(profile["theta_deg"]) if "theta_deg" in profile else float(profile.attrs["theta_deg"])
    mass = float(profile["mass_ratio"]) if "mass_ratio" in profile else float(profile.attrs["mass_ratio"])
    theory = -(mass - 1.0) * math.cos(math.radians(theta))
    fit = fit_proportional(x[used], g[used], g_err[used], x_err=x_err[used],
                           error_floor=settings.error_floor)
    out = xr.Dataset(coords={"y": ("y", y)})
    out["segregation_gradient"] = ("y", g)
    out["segregation_gradient_stderr"] = ("y", g_err)
    out["inverse_effective_temperature"] = ("y", x)
    out["inverse_effective_temperature_stderr"] = ("y", x_err)
    out["used"] = ("y", used.astype(int))
    out["theory_slope"] = ((), theory)
    out["fitted_slope"] = ((), fit.slope)
    out["fitted_slope_stderr"] = ((), fit.slope_stderr)
    ratio = fit.slope / theory if theory != 0 else math.nan
    out["slope_ratio"] = ((), ratio)
    statistical = abs(fit.slope_stderr / theory) if theory != 0 else math.nan
    out["slope_ratio_stderr"] = ((), statistical)
    if "drag_coefficient_replicate" in profile:
        drag = drag_slope_stderr(profile, x, x_err, g, g_err, used, settings)
        out["slope_ratio_drag_stderr"] = ((), drag / abs(theory) if theory != 0 else math.nan)
        out["slope_ratio_total_stderr"] = ((), math.hypot(statistical, float(out["slope_ratio_drag_stderr"])))
    out["fit_chi2_reduced"] = ((), fit.chi2_reduced)
    out["n_points"] = ((), fit.n_points)
    # the c that would put this mixture on the theory's line: 1/T_E ∝ 1/c, so the slope
    # ratio r is c_used / c_implied (issue 33: c where the mixtures need it)
    c_used = (float(np.mean(profile["drag_coefficient"].values[used]))
              if "drag_coefficient" in profile and used.any() else math.nan)
    ratio_err = float(out["slope_ratio_total_stderr"]) if "slope_ratio_total_stderr" in out else statistical
    out["drag_coefficient_used"] = ((), c_used)
    out["drag_coefficient_implied"] = ((), c_used / ratio if ratio else math.nan)
    out["drag_coefficient_implied_stderr"] = ((), abs(c_used * ratio_err / ratio**2) if ratio else math.nan)
    return describe(out)


def drag_slope_stderr(profile: xr.Dataset, x, x_err, g, g_err, used, settings: AnalysisSettings) -> float:
    """Jackknife error of the fitted slope from the c of the tracer fit: the slope refitted
    over the same bins with 1/T_E (and its error) scaled by c/c_j for each replicate j."""
    c = profile["drag_coefficient"].values
    slopes = []
    for c_j in profile["drag_coefficient_replicate"].values:
        scale = c[used] / c_j[used]
        slopes.append(fit_proportional(x[used] * scale, g[used], g_err[used], x_err=x_err[used] * scale,
                                       error_floor=settings.error_floor).slope)
    return jackknife_stderr(slopes)


def segregation_check_dataset(temperatures: xr.Dataset, settings: AnalysisSettings) -> xr.Dataset:
    """Per case (dim ``case``) points and fits for ``fits/segregation_check.nc``."""
    results = []
    for case in temperatures["case"].values:
        profile = temperatures.sel(case=case)
        results.append(case_check(profile, settings))
    out = xr.concat(results, dim=xr.DataArray(temperatures["case"].values, dims="case", name="case"),
                    join="outer")
    for name in ("theta_deg", "mass_ratio", "heavy_fraction_total", "steady_state_status"):
        out[name] = temperatures[name]
    for name in results[0].data_vars:
        out[name].attrs = dict(results[0][name].attrs)
    out.attrs.update({
        "title": "Segregation check: [f(1-f)]^-1 df/dy against 1/T_E (eq. 3.29, figs 13-14)",
        "heavy_fraction_limit": settings.heavy_fraction_limit,
        "drag_coefficient_model": temperatures.attrs.get("drag_coefficient_model", ""),
    })
    return describe(out)
