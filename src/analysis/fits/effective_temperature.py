"""Effective and kinetic temperatures of the mixture layers (§3.2, §4.2, figs 9 and 11).

Effective temperature from the Einstein (fluctuation–dissipation) relation (3.16, 3.30):

    T_E = c π η D,      D = f D_H + (1 − f) D_L                                 (§4.2)

with η = |τ_xy|/γ̇ and D_H, D_L the species self-diffusivities of the DEM fields, and c the
Stokes coefficient from the tracer study (:class:`analysis.fits.drag.DragCoefficientModel`,
evaluated at the local φ of the bin when c(φ) was fitted).  Where one species is absent its
diffusivity is undefined and D is the other's.  Kinetic granular temperature (4.1):

    T_K = ½ [f m_H u_H² + (1 − f) m_L u_L²]

(``granular_temperature`` of the fields), with u_s² the mean square of the full three-component
fluctuation velocity of species s (see :mod:`analysis.fields.profiles`; the paper does not say total or
per component, and a per-component u² would make T_E/T_K three times larger).  The paper finds T_E/T_K ≈ 10–100 (one to two
orders of magnitude).  Errors are propagated to first order from the independent errors of
η, D_H, D_L and T_K; c is held at its fitted value in these errors.  Its own uncertainty is
carried separately: with the delete-one-run jackknife replicates of the tracer fit
(:func:`analysis.fits.drag.drag_model_replicates`) the file holds c of every replicate in
every bin (``drag_coefficient_replicate``) and their jackknife error
(``drag_coefficient_stderr``).  That error is common to every bin and every case (one tracer
fit), so it is not added bin by bin; :mod:`analysis.fits.segregation_check` refits its slope
with each replicate.
"""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

from analysis.core import paper
from analysis.core.variables import describe
from analysis.fields.bulk_region import bulk_mask
from analysis.fields.finished_cases import AnalysisSettings, steady_state_status
from analysis.fits.resampling import jackknife_stderr

#: the analysis settings (:class:`analysis.fields.finished_cases.AnalysisSettings`) that
#: temperature_dataset reads, its callees' included: what its rule passes
ANALYSIS_SETTINGS = ("bulk_exclusion", "surface_ratio")


def mean_diffusivity(ds: xr.Dataset):
    """D = f D_H + (1 − f) D_L and its error; one species' D where the other is absent."""
    f = np.nan_to_num(ds["heavy_fraction"].values)
    dh, dl = ds["diffusivity_heavy"].values, ds["diffusivity_light"].values
    eh, el = ds["diffusivity_heavy_stderr"].values, ds["diffusivity_light_stderr"].values
    both = np.isfinite(dh) & np.isfinite(dl)
    d = np.where(both, f * np.nan_to_num(dh) + (1 - f) * np.nan_to_num(dl),
                 np.where(np.isfinite(dh), dh, dl))
    e = np.where(both, np.sqrt((f * np.nan_to_num(eh)) ** 2 + ((1 - f) * np.nan_to_num(el)) ** 2),
                 np.where(np.isfinite(dh), eh, el))
    return d, e


def drag_coefficient_profile(drag_model, phi) -> np.ndarray:
    """c of ``drag_model`` in every bin of packing fraction ``phi`` (a bin without φ takes
    the median φ of the others)."""
    phi = np.asarray(phi, dtype=float)
    c = np.asarray(drag_model(np.nan_to_num(phi, nan=np.nanmedian(phi))), dtype=float)
    return np.broadcast_to(c, phi.shape).copy()


def temperature_profiles(ds: xr.Dataset, drag_model, settings: AnalysisSettings,
                         drag_replicates=()) -> xr.Dataset:
    """T_E, T_K and T_E/T_K against y for one case (fields Dataset ``ds``); with
    ``drag_replicates`` (the c models of the tracer fit's jackknife replicates) also c of
    each replicate per bin and its jackknife error."""
    y = ds["y"].values
    phi = ds["packing_fraction"].values
    c = drag_coefficient_profile(drag_model, phi)
    eta, eta_err = ds["viscosity"].values, ds["viscosity_stderr"].values
    d, d_err = mean_diffusivity(ds)
    with np.errstate(invalid="ignore", divide="ignore"):
        t_e = c * math.pi * eta * d
        t_e_err = np.abs(t_e) * np.sqrt((eta_err / eta) ** 2 + (d_err / d) ** 2)
        t_k, t_k_err = ds["granular_temperature"].values, ds["granular_temperature_stderr"].values
        ratio = t_e / t_k
        ratio_err = np.abs(ratio) * np.sqrt((t_e_err / t_e) ** 2 + (t_k_err / t_k) ** 2)
    mask = bulk_mask(ds, settings.bulk_exclusion, settings.surface_ratio)
    out = xr.Dataset(coords={"y": ("y", y)})
    profiles = {
        "effective_temperature": (t_e, t_e_err), "granular_temperature": (t_k, t_k_err),
        "temperature_ratio": (ratio, ratio_err), "diffusivity": (d, d_err),
        "viscosity": (eta, eta_err),
    }
    for name, (value, err) in profiles.items():
        out[name] = ("y", value, {"ancillary_variables": f"{name}_stderr"})
        out[f"{name}_stderr"] = ("y", err)
    out["diffusivity"].attrs["comment"] = "mean diffusivity D = f D_H + (1 - f) D_L"
    out["drag_coefficient"] = ("y", c)
    if len(drag_replicates) >= 2:
        replicates = np.array([drag_coefficient_profile(m, phi) for m in drag_replicates])
        out["drag_coefficient_replicate"] = (("drag_replicate", "y"), replicates)
        out["drag_coefficient_stderr"] = ("y", jackknife_stderr(replicates, axis=0))
    out["packing_fraction"] = ("y", phi)
    out["heavy_fraction"] = ("y", ds["heavy_fraction"].values)
    out["heavy_fraction_stderr"] = ("y", ds["heavy_fraction_stderr"].values)
    if "heavy_fraction_gradient_stderr" in ds:  # analysis.fields.steady_errors
        out["heavy_fraction_gradient_stderr"] = ("y", ds["heavy_fraction_gradient_stderr"].values)
    out["in_bulk"] = ("y", mask.astype(int))
    out.attrs.update({k: ds.attrs[k] for k in ("case", "study", "theta_deg", "mass_ratio",
                                               "heavy_fraction_total") if k in ds.attrs})
    out.attrs["steady_state_status"] = steady_state_status(ds)
    out.attrs["drag_coefficient_model"] = drag_model.description
    return describe(out)


def temperature_dataset(datasets, drag_model, settings: AnalysisSettings,
                        drag_replicates=()) -> xr.Dataset:
    """All cases stacked along ``case`` (outer join on y) for ``fits/effective_temperature.nc``;
    ``drag_replicates`` as for :func:`temperature_profiles`."""
    profiles = [temperature_profiles(ds, drag_model, settings, drag_replicates) for ds in datasets]
    names = [p.attrs["case"] for p in profiles]
    stacked = xr.concat([p.drop_attrs() if hasattr(p, "drop_attrs") else p for p in profiles],
                        dim=xr.DataArray(names, dims="case", name="case"), join="outer",
                        fill_value=np.nan)
    for key in ("theta_deg", "mass_ratio", "heavy_fraction_total"):
        stacked[key] = ("case", [float(p.attrs.get(key, np.nan)) for p in profiles])
    stacked["steady_state_status"] = ("case", np.array([p.attrs["steady_state_status"] for p in profiles], dtype=str))
    for name in stacked.data_vars:
        src = profiles[0][name] if name in profiles[0] else None
        if src is not None:
            stacked[name].attrs = dict(src.attrs)
    in_bulk = stacked["in_bulk"].fillna(0) == 1
    steady = stacked["steady_state_status"] == "steady"
    ratio = stacked["temperature_ratio"].where(in_bulk & steady & (stacked["temperature_ratio"] > 0))
    values = ratio.values[np.isfinite(ratio.values)]
    per_case = []
    for name, row in zip(stacked["case"].values, ratio.values):
        finite = row[np.isfinite(row)]
        if finite.size:
            per_case.append(f"{name}: {np.median(finite):.3g} ({finite.size} bins)")
    stacked.attrs.update({
        "bulk_temperature_ratio_per_case": ", ".join(per_case) or "none",
        "title": "Effective temperature T_E = c pi eta D and kinetic temperature T_K (figs 9, 11)",
        "drag_coefficient_model": drag_model.description,
        "bulk_temperature_ratio_median": float(np.median(values)) if values.size else math.nan,
        "bulk_temperature_ratio_min": float(values.min()) if values.size else math.nan,
        "bulk_temperature_ratio_max": float(values.max()) if values.size else math.nan,
        "bulk_temperature_ratio_n_bins": int(values.size),
        "paper_temperature_ratio_range": list(paper.TEMPERATURE_RATIO_RANGE.value),
    })
    return describe(stacked)
