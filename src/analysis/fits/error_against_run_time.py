"""Statistical error against run time (how long must a scene run?).

Every fields file stores the block means of its production window, so the fields of the first
k blocks can be rebuilt (:func:`analysis.fields.profiles.rebuild_fields`) as if the run had stopped
there.  For k = 1 … n_blocks this module records, against the simulated production time
t_k (``block_end_time``) and the wall-clock seconds W_k (``block_wall_seconds``, from the
start of production):

* per case, the median over the bulk bins of the relative standard error σ_X/|X| of the main
  fields (v_x, φ, τ_xy, γ̇, η, D, T_K) and the absolute standard error of f (mixtures);
* per scene, b and its standard error refitted on the k-block fields of every case
  (:mod:`analysis.fits.diffusivity_fit`), and c refitted on the first k tracer runs
  (:mod:`analysis.fits.drag`; the pooled c is the weighted mean over inclinations), with the same
  delete-one-block (run) jackknife errors as the final fits, so at k = n_blocks the values
  are those of ``diffusivity.nc`` and ``drag.nc``;
* per mixture case, the RMS over the bulk of f_DEM,k − f_model (the predictor evaluated once
  with the final b and c; it shows the statistical error converging onto the model error).

For independent blocks the errors fall as t^-½.  Fitting σ_b/b = A W^-½ through the measured
prefixes (k ≥ 2) gives the production wall time to reach a target relative error ε,
W_ε = (A/ε)², and the scene's wall time adds the fixed cost of spin-up and equilibration of
the cases involved: overhead = Σ (wall_seconds − W_n).  With only two blocks the estimate
rests on one point and is rough; it is reported as such.
"""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

from analysis.core.variables import describe
from analysis.fields.bulk_region import bulk_mask
from analysis.fields.finished_cases import AnalysisSettings, is_steady
from analysis.fields.profiles import rebuild_fields
from analysis.fits import diffusivity_fit, drag
from analysis.fits.diffusivity_fit import diffusivity_fit_dataset
from analysis.fits.drag import drag_fit_dataset
from analysis.fits.regression import weighted_mean
from analysis.fits.resampling import leave_one_block_out

#: the analysis settings (:class:`analysis.fields.finished_cases.AnalysisSettings`) that
#: error_against_run_time_dataset reads, its callees' included: what its rule passes
ANALYSIS_SETTINGS = tuple(dict.fromkeys(("target_relative_error", "bulk_exclusion", "surface_ratio",
                                           *drag.ANALYSIS_SETTINGS,
                                           *diffusivity_fit.ANALYSIS_SETTINGS)))

#: field -> "relative" (σ/|X|) or "absolute" (σ)
MAIN_FIELDS = {
    "velocity_x": "relative", "packing_fraction": "relative", "shear_stress": "relative",
    "shear_rate": "relative", "viscosity": "relative", "diffusivity_light": "relative",
    "diffusivity_heavy": "relative", "granular_temperature": "relative",
    "heavy_fraction": "absolute",
}


def has_blocks(ds: xr.Dataset) -> bool:
    return "block_number_density" in ds and "block_end_time" in ds and "block_wall_seconds" in ds


def prefix_fields(ds: xr.Dataset) -> list[xr.Dataset]:
    """Fields rebuilt from the first k blocks, k = 1 … n_blocks."""
    return [rebuild_fields(ds, slice(0, k)) for k in range(1, ds.sizes["block"] + 1)]


def field_errors(prefixes: list[xr.Dataset], mask: np.ndarray) -> np.ndarray:
    """(n_fields, n_prefixes) bulk-median standard errors (relative or absolute)."""
    out = np.full((len(MAIN_FIELDS), len(prefixes)), np.nan)
    for j, fields in enumerate(prefixes):
        for i, (name, kind) in enumerate(MAIN_FIELDS.items()):
            if name not in fields:
                continue
            value, err = fields[name].values, fields[f"{name}_stderr"].values
            with np.errstate(invalid="ignore", divide="ignore"):
                e = err / np.abs(value) if kind == "relative" else err
            e = e[mask & np.isfinite(e)]
            if name == "heavy_fraction" and not np.any(fields[name].values[mask] > 0):
                continue
            out[i, j] = float(np.median(e)) if e.size else np.nan
    return out


def target_time(times, relative_errors, target: float) -> tuple[float, float]:
    """(A, t_target) of σ/X = A t^-½ through the finite points; t_target = (A/target)²."""
    t, r = np.asarray(times, float), np.asarray(relative_errors, float)
    ok = np.isfinite(t) & np.isfinite(r) & (t > 0) & (r > 0)
    if not ok.any():
        return math.nan, math.nan
    amplitude = float(np.exp(np.mean(np.log(r[ok]) + 0.5 * np.log(t[ok]))))
    return amplitude, (amplitude / target) ** 2


def loglog_slope(times, errors) -> float:
    t, e = np.asarray(times, float), np.asarray(errors, float)
    ok = np.isfinite(t) & np.isfinite(e) & (t > 0) & (e > 0)
    if ok.sum() < 2:
        return math.nan
    return float(np.polyfit(np.log(t[ok]), np.log(e[ok]), 1)[0])


def error_against_run_time_dataset(fields_datasets, tracer_cases, comparisons, settings: AnalysisSettings,
                        scene_name: str) -> xr.Dataset:
    """The error-against-run-time Dataset of a scene (``fits/error_against_run_time.nc``).

    fields_datasets : fields of base, mixture and tracer cases.
    tracer_cases : list of (tracers, tracer_fields, base_fields).
    comparisons : list of comparison Datasets (``continuum/<case>/comparison.nc``).
    """
    with_blocks = [ds for ds in fields_datasets if has_blocks(ds)]
    without = [str(ds.attrs.get("case")) for ds in fields_datasets if not has_blocks(ds)]
    n_prefix = max([ds.sizes["block"] for ds in with_blocks], default=0)
    names = [str(ds.attrs.get("case")) for ds in with_blocks]
    studies = [str(ds.attrs.get("study")) for ds in with_blocks]
    sim = np.full((len(with_blocks), n_prefix), np.nan)
    wall = np.full_like(sim, np.nan)
    errors = np.full((len(with_blocks), len(MAIN_FIELDS), n_prefix), np.nan)
    rms_f = np.full_like(sim, np.nan)
    overhead = np.zeros(len(with_blocks))
    prefixes_of = {}
    model_f = {str(c.attrs.get("case")): c for c in comparisons}
    for i, ds in enumerate(with_blocks):
        prefixes = prefix_fields(ds)
        prefixes_of[(studies[i], names[i])] = prefixes
        k = len(prefixes)
        sim[i, :k] = ds["block_end_time"].values
        wall[i, :k] = ds["block_wall_seconds"].values
        overhead[i] = float(ds.attrs.get("wall_seconds", wall[i, k - 1])) - wall[i, k - 1]
        mask = bulk_mask(ds, settings.bulk_exclusion, settings.surface_ratio)
        errors[i, :, :k] = field_errors(prefixes, mask)
        if studies[i] == "mixture" and names[i] in model_f:
            predicted = model_f[names[i]]["predicted_heavy_fraction"].values
            for j, fields in enumerate(prefixes):
                diff = predicted - fields["heavy_fraction"].values
                ok = mask & np.isfinite(diff)
                rms_f[i, j] = float(np.sqrt(np.mean(diff[ok] ** 2))) if ok.any() else np.nan

    out = xr.Dataset(coords={
        "case": ("case", names),
        "prefix": ("prefix", np.arange(1, n_prefix + 1)),
        "field": ("field", list(MAIN_FIELDS)),
    })
    out["study"] = ("case", np.array(studies, dtype=str))
    out["simulated_time"] = (("case", "prefix"), sim)
    out["wall_seconds"] = (("case", "prefix"), wall)
    out["overhead_wall_seconds"] = ("case", overhead)
    out["field_error"] = (("case", "field", "prefix"), errors)
    out["field_error_kind"] = ("field", list(MAIN_FIELDS.values()))
    out["heavy_fraction_rms_difference"] = (("case", "prefix"), rms_f)

    # b against run time: refit on the k-block fields of every steady base and mixture case
    b_cases = [(s, n) for s, n in zip(studies, names) if s in ("base", "mixture")
               and is_steady(with_blocks[names.index(n)])]
    n_b = min([len(prefixes_of[c]) for c in b_cases], default=0)
    b_val, b_err, b_wall, b_sim = (np.full(n_prefix, np.nan) for _ in range(4))
    originals = [with_blocks[names.index(c[1])] for c in b_cases]
    for j in range(n_b):
        # the same estimator as fits/diffusivity.nc: weighted fit, delete-one-block jackknife
        replicates = leave_one_block_out(originals, first_blocks=j + 1)
        fit = diffusivity_fit_dataset([prefixes_of[c][j] for c in b_cases], settings, replicates)
        b_val[j] = fit.attrs["b"]
        b_err[j] = fit.attrs["b_stderr"] if replicates else np.nan  # one block: no error
        idx = [names.index(c[1]) for c in b_cases]
        b_wall[j] = float(np.sum(wall[idx, j]))
        b_sim[j] = float(np.mean(sim[idx, j]))
    out["b"] = ("prefix", b_val)
    out["b_stderr"] = ("prefix", b_err)
    out["b_wall_seconds"] = ("prefix", b_wall)
    out["b_simulated_time"] = ("prefix", b_sim)

    # c against run time: refit on the first r tracer runs
    c_val, c_err, c_wall, c_sim = (np.full(n_prefix, np.nan) for _ in range(4))
    if tracer_cases:
        n_runs = min(int(np.max(t["block"].values)) + 1 for t, _, _ in tracer_cases)
        for r in range(1, n_runs + 1):
            # η while recorded from the case's fields over all its runs (as fits/drag.nc)
            subset = [(t.isel(tracer=np.flatnonzero(t["block"].values < r)), base, flow)
                      for t, flow, base in tracer_cases]
            drag = drag_fit_dataset(subset, settings)
            c, e = drag["c"].values, drag["c_stderr"].values
            ok = np.isfinite(c) & np.isfinite(e)
            if ok.any() and r - 1 < n_prefix:
                c_val[r - 1], c_err[r - 1] = weighted_mean(c[ok], e[ok])
                if r < 2:  # one run: no jackknife error
                    c_err[r - 1] = np.nan
            if r - 1 < n_prefix:
                tw = [float(f["block_wall_seconds"].values[r - 1]) for _, f, _ in tracer_cases
                      if has_blocks(f) and f.sizes["block"] >= r]
                ts = [float(f["block_end_time"].values[r - 1]) for _, f, _ in tracer_cases
                      if has_blocks(f) and f.sizes["block"] >= r]
                c_wall[r - 1] = float(np.sum(tw)) if tw else np.nan
                c_sim[r - 1] = float(np.mean(ts)) if ts else np.nan
    out["c_pooled"] = ("prefix", c_val)
    out["c_pooled_stderr"] = ("prefix", c_err)
    out["c_wall_seconds"] = ("prefix", c_wall)
    out["c_simulated_time"] = ("prefix", c_sim)

    target = settings.target_relative_error
    attrs = {"title": "Statistical error against run time", "scene": scene_name,
             "target_relative_error": target, "cases_without_block_means": "; ".join(without)}
    for name, val, err, w, t, cases in (
            ("b", b_val, b_err, b_wall, b_sim, [c[1] for c in b_cases]),
            ("c", c_val, c_err, c_wall, c_sim, [str(t.attrs.get("case")) for t, _, _ in tracer_cases])):
        with np.errstate(invalid="ignore", divide="ignore"):
            rel = np.abs(err / val)
        amp_w, w_target = target_time(w, rel, target)
        amp_t, t_target = target_time(t, rel, target)
        idx = [names.index(c) for c in cases if c in names]
        fixed = float(np.sum(overhead[idx])) if idx else math.nan
        finite = np.flatnonzero(np.isfinite(rel))
        attrs.update({
            f"{name}_relative_error_final": float(rel[finite[-1]]) if finite.size else math.nan,
            f"{name}_error_amplitude_wall": amp_w,
            f"{name}_production_wall_seconds_to_target": w_target,
            f"{name}_overhead_wall_seconds": fixed,
            f"{name}_wall_seconds_to_target": w_target + fixed if math.isfinite(w_target) else math.nan,
            f"{name}_simulated_time_to_target": t_target,
            f"{name}_wall_seconds_run": float(np.nanmax(w)) + fixed if np.isfinite(w).any() else math.nan,
            f"{name}_prefixes_with_error": int(finite.size),
            f"{name}_loglog_slope": loglog_slope(w, rel),
        })
    slopes = [loglog_slope(sim[i], errors[i, j]) for i in range(len(names))
              for j in range(len(MAIN_FIELDS))]
    slopes = [s for s in slopes if math.isfinite(s)]
    attrs["field_error_loglog_slope_median"] = float(np.median(slopes)) if slopes else math.nan
    out.attrs.update(attrs)
    return describe(out)
