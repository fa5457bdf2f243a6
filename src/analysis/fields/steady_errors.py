"""Errors of a mixture's production means that count the slow fluctuations of its segregation.

The production of a mixture is ``protocol.production_time`` (100 (d/g)^½) split into
``protocol.n_blocks`` (5) blocks, and a field's error is that of the block means
(:mod:`analysis.fields.block_average`).  The composition f(y) of a segregated layer,
however, fluctuates on the time scale of its segregation mode: the f(y) of successive
10 (d/g)^½ equilibration segments of the reference mixtures at steady state have a
statistical inefficiency of 3–10 segments, so 20 (d/g)^½ blocks are correlated and their
spread understates the error of the 100 (d/g)^½ mean (by a median factor of 2.7 in the
mixing zone of the 25° mixture, 1.8 at 28°).  The equilibration segments that led up to production measure that error
directly: for a bin's f over the last ``span`` segments of the run that went on into
production (``equilibration_heavy_fraction``, one mean per ``protocol.segment_time``),

    σ²(mean of w segments) = s² g_w / w,
    g_w = (1 + a)/(1 − a) − 2a(1 − aʷ) / (w (1 − a)²),                  (AR(1), exact)

with s² the variance of the residuals about a fitted trend (a remaining relaxation is not
noise) over n − p g degrees of freedom (each of the p fitted parameters absorbs about g
samples' worth of the variance of a correlated series; p = 2 for a line, 4 for a line and a
relaxation whose amplitude and τ are fitted), a the AR(1) coefficient equivalent to the
residuals' statistical inefficiency
g = (1 + a)/(1 − a) as :func:`analysis.fields.correlation.correlated_mean` measures it
(the larger of the bias-corrected AR(1) and pymbar's integrated estimates), and
w = production_time / segment_time the production window in segments.  For f(y) and the
heavy centre of mass the trend is a line.  For v_x, γ̇ and φ it is a line plus the flow's
relaxation after the spin-up, x(t) = S + b t + A exp(−t/τ), with τ that of the kinetic energy
fitted as S + A exp(−t/τ) (:func:`relaxation_time`; a line alone where it shows none).  A
bracket certifies within about one relaxation time, so its last 100 segments hold the
transient: after the spin-up the flow of the f_T = 0.75 mixture
accelerated from v_x 4.4 to 8.8 (g d)^½ at y = 20.5 d over its first 30 segments (τ ≈ 11
segments), and about a line that acceleration read as noise of inefficiency 20-25, its v_x
errors 15-40 times the blocks' (against 0.9-3.3 about the relaxation).  On AR(1) series that
relax by 6 standard deviations (τ = 10 segments, 80 segments) the error about the relaxation
covers the next window's mean in 59-63 % of the draws, about a line in 85-91 % (1.7-1.9
times too large); on stationary ones in 67-68 % either way.  The composition keeps its line
on purpose: taken about Δy's own relaxation its errors fall (heavy centre of mass 0.027 →
0.011 d at 24°, 0.039 → 0.021 d at 26°) below the spread the bracket leaves between its two
starts (half the certified Δy gap is 0.04 d at 24°), a systematic that the comparison does
not yet carry; the slow remainder about a line stands in for part of it.  The heavy-particle
centre of mass, a number-weighted mean height, is treated the same way through its own
segment series, ȳ_H = ȳ − (1 − f_T) Δy (mean height of all flowing particles ȳ, Δy the
light-minus-heavy separation; equal particle volumes), and so is df/dy (the central
difference :func:`numpy.gradient` is linear, so the gradient of the production mean is the
mean of the segments' gradients): its error from the segment series of the gradient counts
the correlation between neighbouring bins that a propagation of independent bin errors
misses (the slow mode moves neighbouring bins together).

On AR(1) series (a = 0.5–0.9; 100 segments, then a 10-segment window) this error covers the
window's mean in 66–69 % of 1,000 draws, against 20–48 % for the spread of 5 blocks of the
window (tests/test_steady_errors.py).  The flow fields are treated the same way where the
fields hold their segment series (``equilibration_velocity_x``, ``equilibration_number_density``:
mixtures run since issue 33 point 4): v_x(y), γ̇(y) = its central difference, φ(y) = n V; the
mixtures run before keep their block errors for these.  A run with fewer than ``minimum`` such segments
(short test scenes), or one too short for its own correlation (n − 2g < ``MINIMUM_FREEDOM``),
keeps its block errors.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import xarray as xr
from scipy import optimize

from analysis.continuum import PARTICLE_VOLUME
from analysis.fields.correlation import INEFFICIENCY_SPAN, ar1_finite_inefficiency, correlated_mean

#: fewer equilibration segments than this: the block errors are kept.  Measured on AR(1)
#: series (1,000 draws each, then a 10-segment window; tests/test_steady_errors.py): the
#: error covers the window's mean in 65 % / 59 % of the draws at 40 segments for a = 0.5 /
#: 0.8 (g = 3 / 9, the range of the mixtures' f and flow series), as at 50 (66 % / 59 %)
#: and 100 (67 % / 67 %); at 30 it falls to 62 % / 51 %, at 20 to 55 % / 37 %.  The issue's
#: first runs kept 50; the 26° rerun certified after 48 segments, and nothing tells 48 from 50.
MINIMUM_SEGMENTS = 40
#: fewer degrees of freedom n − p g than this: the series is too short for its correlation
MINIMUM_FREEDOM = 10
#: a relaxation's amplitude must exceed this many of its errors to be taken out
RELAXATION_SIGNIFICANCE = 3.0


def window_inefficiency(g: float, window: float) -> float:
    """g_w of a mean over ``window`` successive samples of an AR(1) series whose
    (long-series) statistical inefficiency is ``g`` (module docstring); 1 for g ≤ 1."""
    if not math.isfinite(g) or g <= 1.0:
        return 1.0
    return ar1_finite_inefficiency((g - 1.0) / (g + 1.0), float(window))


def relaxation_time(series, span: int = INEFFICIENCY_SPAN) -> float:
    """τ, in samples, of S + A exp(−t/τ) least-squares fitted to the last ``span`` finite
    values of a run's summary series (t their positions in ``series``); NaN where the series
    shows no relaxation within the span: fewer than ``MINIMUM_FREEDOM`` values, a fit that
    fails, τ at its bounds (half a sample; five spans, where the trend is a line), or an
    amplitude within ``RELAXATION_SIGNIFICANCE`` of its error (the fit's, widened by √g of
    its residuals: a stationary series' wiggles are not a relaxation)."""
    x = np.asarray(series, dtype=float)
    t = np.flatnonzero(np.isfinite(x))[-span:].astype(float)
    x = x[t.astype(int)]
    if x.size < MINIMUM_FREEDOM or np.ptp(x) == 0.0:
        return math.nan
    t = t - t[0]
    lower, upper = 0.5, 5.0 * max(float(t[-1]), 1.0)
    tail = float(np.mean(x[-max(3, x.size // 10):]))
    def model(t, level, amplitude, tau):
        return level + amplitude * np.exp(-t / tau)

    try:
        with np.errstate(over="ignore", invalid="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", optimize.OptimizeWarning)
            (level, amplitude, tau), covariance = optimize.curve_fit(
                model, t, x, p0=(tail, float(x[0]) - tail, max(float(t[-1]) / 5.0, 2.0 * lower)),
                bounds=((-np.inf, -np.inf, lower), (np.inf, np.inf, upper)), maxfev=20000)
    except (RuntimeError, ValueError):
        return math.nan
    if not lower * 1.01 < tau < upper * 0.99:
        return math.nan
    g = correlated_mean(x - model(t, level, amplitude, tau)).statistical_inefficiency
    amplitude_error = math.sqrt(abs(float(covariance[1, 1]))) * math.sqrt(max(g, 1.0))
    if not abs(amplitude) > RELAXATION_SIGNIFICANCE * amplitude_error:
        return math.nan
    return float(tau)


def window_mean_error(series, window: float, span: int = INEFFICIENCY_SPAN,
                      minimum: int = MINIMUM_SEGMENTS,
                      relaxation: float = math.nan) -> tuple[float, float]:
    """(σ, g) of a mean over ``window`` successive samples of the process the last
    ``span`` finite values of ``series`` sample, about a line plus exp(−t/``relaxation``)
    where that is finite (t the values' positions in ``series``; module docstring); (NaN, NaN)
    with fewer than ``minimum`` of them, (NaN, g) when n − p g < ``MINIMUM_FREEDOM`` (p = 2,
    or 4 with the relaxation).  A constant series has σ = 0."""
    x = np.asarray(series, dtype=float)
    t = np.flatnonzero(np.isfinite(x))[-span:]
    x = x[t]
    if x.size < minimum:
        return math.nan, math.nan
    t = (t - t[0]).astype(float)
    columns = [np.ones_like(t), t]
    if math.isfinite(relaxation) and relaxation > 0:
        columns.append(np.exp(-t / relaxation))
    basis = np.stack(columns, axis=1)
    residuals = x - basis @ np.linalg.lstsq(basis, x, rcond=None)[0]
    if np.max(np.abs(residuals)) <= 1e-12 * max(1.0, float(np.max(np.abs(x)))):  # constant
        return 0.0, 1.0
    g = correlated_mean(residuals).statistical_inefficiency
    freedom = x.size - (basis.shape[1] + (basis.shape[1] > 2)) * g
    if freedom < MINIMUM_FREEDOM:
        return math.nan, g
    variance = float(np.dot(residuals, residuals)) / freedom
    return math.sqrt(variance * window_inefficiency(g, window) / window), g


def production_window_segments(ds: xr.Dataset) -> float:
    """Production time over segment time: the production mean's length in segments."""
    a = ds.attrs
    segment = float(a.get("equilibration_segment_time", a.get("protocol_segment_time", math.nan)))
    production = float(a.get("production_time", a.get("protocol_production_time", math.nan)))
    return production / segment if segment > 0 else math.nan


def heavy_centre_of_mass_series(ds: xr.Dataset) -> np.ndarray:
    """ȳ_H per equilibration segment: ȳ − (1 − f_T) Δy (module docstring)."""
    light_fraction = 1.0 - float(ds.attrs["heavy_fraction_total"])
    return ds["equilibration_mean_height"].values - light_fraction * ds["equilibration_separation"].values


def with_correlated_composition_errors(ds: xr.Dataset, span: int = INEFFICIENCY_SPAN,
                                       minimum: int = MINIMUM_SEGMENTS) -> xr.Dataset:
    """A mixture's fields with ``heavy_fraction_stderr`` the error of the production mean
    from its equilibration segments (module docstring) in every bin where one is measured,
    the block error kept as ``heavy_fraction_block_stderr`` and the inefficiency per bin as
    ``heavy_fraction_inefficiency``, the error of df/dy as ``heavy_fraction_gradient_stderr``;
    the heavy centre of mass's own error as the attribute ``heavy_centre_of_mass_stderr``.  Unchanged (the same object) for a case without
    ``equilibration_heavy_fraction`` or with fewer than ``minimum`` segments."""
    if "equilibration_heavy_fraction" not in ds or "heavy_fraction_stderr" not in ds:
        return ds
    profiles = ds["equilibration_heavy_fraction"].transpose("segment", "y").values
    if int(np.isfinite(profiles).any(axis=1).sum()) < minimum:
        return ds
    window = production_window_segments(ds)
    if not math.isfinite(window) or window <= 0:
        return ds
    errors, inefficiencies = np.full(ds.sizes["y"], np.nan), np.full(ds.sizes["y"], np.nan)
    for j in range(profiles.shape[1]):
        errors[j], inefficiencies[j] = window_mean_error(profiles[:, j], window, span, minimum)
    out = ds.copy()
    block = ds["heavy_fraction_stderr"]
    out["heavy_fraction_block_stderr"] = block.copy()
    measured = np.isfinite(errors)
    out["heavy_fraction_stderr"] = block.copy(data=np.where(measured, errors, block.values))
    out["heavy_fraction_stderr"].attrs["comment"] = (
        f"error of the production mean from the last {span} equilibration segments "
        "(statistical inefficiency per bin; analysis.fields.steady_errors)")
    out["heavy_fraction_inefficiency"] = ("y", inefficiencies)
    gradients = np.gradient(profiles, ds["y"].values, axis=1)
    gradient_errors = np.array([window_mean_error(gradients[:, j], window, span, minimum)[0]
                                for j in range(gradients.shape[1])])
    out["heavy_fraction_gradient_stderr"] = ("y", gradient_errors)
    if {"equilibration_mean_height", "equilibration_separation"} <= set(ds.data_vars) \
            and "heavy_fraction_total" in ds.attrs:
        centre_error, _ = window_mean_error(heavy_centre_of_mass_series(ds), window, span, minimum)
        out.attrs["heavy_centre_of_mass_stderr"] = centre_error
    out.attrs["composition_error_note"] = (
        f"f(y) errors from the last {span} equilibration segments with their correlation "
        f"(production window {window:.3g} segments; median inefficiency "
        f"{np.nanmedian(inefficiencies):.3g}; about a line); block errors in "
        "heavy_fraction_block_stderr")
    return _with_correlated_flow_errors(out, window, span, minimum)


def _summary_relaxation(ds: xr.Dataset, name: str, span: int) -> float:
    """τ (segments) of the run's summary series ``name`` where the fields hold it, else NaN."""
    return relaxation_time(ds[name].values, span) if name in ds else math.nan


def _trend_words(relaxation: float, summary: str) -> str:
    """How the residuals were taken, for the notes written into the fields."""
    return (f"about a line and the relaxation exp(-t/{relaxation:.3g} segments) of {summary}"
            if math.isfinite(relaxation) else "about a line")


def _flow_series(ds: xr.Dataset) -> dict[str, np.ndarray]:
    """The equilibration segments' v_x(y), γ̇(y) (the same central difference as the
    production's) and φ(y) = n V, where the fields hold them (mixtures run since issue 33)."""
    if "equilibration_velocity_x" not in ds or "equilibration_number_density" not in ds:
        return {}
    velocity = ds["equilibration_velocity_x"].transpose("segment", "y").values
    density = ds["equilibration_number_density"].transpose("segment", "y").values
    recorded = np.isfinite(velocity).any(axis=1)
    velocity, density = velocity[recorded], density[recorded]
    return {"velocity_x": velocity, "shear_rate": np.gradient(velocity, ds["y"].values, axis=1),
            "packing_fraction": density * PARTICLE_VOLUME}


def _flow_window_errors(series_ds: xr.Dataset, window: float, span: int,
                        minimum: int) -> tuple[dict[str, np.ndarray], float]:
    """({name: error per bin} of v_x, γ̇ and φ production means over ``window`` segments from
    the segment series that ``series_ds`` holds, the kinetic energy's relaxation τ in
    segments); empty with fewer than ``minimum`` recorded segments."""
    series = _flow_series(series_ds)
    if not series or len(next(iter(series.values()))) < minimum:
        return {}, math.nan
    relaxation = _summary_relaxation(series_ds, "equilibration_kinetic_energy", span)
    return {name: np.array([window_mean_error(values[:, j], window, span, minimum, relaxation)[0]
                            for j in range(values.shape[1])])
            for name, values in series.items()}, relaxation


def _apply_flow_errors(ds: xr.Dataset, errors: dict[str, np.ndarray], comment: str) -> list[str]:
    """Set each ``<name>_stderr`` of ``ds`` (in place) to ``errors[name]`` where finite, the
    block error kept as ``<name>_block_stderr``; "<name> k of n" for the bins kept at their
    block errors."""
    kept = []
    for name, values in errors.items():
        if f"{name}_stderr" not in ds:
            continue
        block = ds[f"{name}_stderr"]
        fallen_back = ~np.isfinite(values) & np.isfinite(block.values)
        kept.append(f"{name} {int(fallen_back.sum())} of {values.size}")
        ds[f"{name}_block_stderr"] = block.copy()
        ds[f"{name}_stderr"] = block.copy(data=np.where(np.isfinite(values), values, block.values))
        ds[f"{name}_stderr"].attrs["comment"] = comment
    return kept


def _with_correlated_flow_errors(ds: xr.Dataset, window: float, span: int, minimum: int) -> xr.Dataset:
    """v_x, γ̇ and φ errors of the production means from their own equilibration segments,
    as f's (module docstring); the block errors kept as ``<name>_block_stderr``."""
    errors, relaxation = _flow_window_errors(ds, window, span, minimum)
    if not errors:
        return ds
    kept = _apply_flow_errors(ds, errors, (
        f"error of the production mean from the last {span} equilibration segments "
        "(statistical inefficiency per bin; analysis.fields.steady_errors)"))
    ds.attrs["flow_error_note"] = (
        f"v_x, shear rate and phi errors from the last {span} equilibration segments with their "
        f"correlation ({_trend_words(relaxation, 'the kinetic energy')}; bins kept at their "
        f"block errors, too short a series for their correlation: {', '.join(kept)}); block errors in "
        "<name>_block_stderr")
    ds.attrs["flow_relaxation_segments"] = relaxation
    return ds


#: the case attributes a borrowed flow series must share with the fields it serves
FLOW_SERIES_CASE_KEYS = ("theta_deg", "mass_ratio", "heavy_fraction_total", "layer_height_nominal",
                         "length_x", "length_z", "friction", "bin_width")


def with_flow_errors_from(ds: xr.Dataset, flow_series: xr.Dataset, span: int = INEFFICIENCY_SPAN,
                          minimum: int = MINIMUM_SEGMENTS) -> xr.Dataset:
    """A mixture's fields without flow series of their own (run before they were recorded)
    with v_x, γ̇ and φ errors from the segment series of another run of the same case
    (``flow_series``, :func:`analysis.campaign.flow_series.flow_series_dataset`: each start
    of a rerun's bracket, dims start × segment × y, bins from the base as the fields'):

        σ²(bin) = mean over the starts that measure it of s² g_w / w (module docstring),

    the error of a ``w``-segment production mean of the same process, measured on a run that
    did not make these means.  ``ValueError`` for a series of another case or with fewer bins
    than the fields; unchanged (the same object) for fields with their own flow errors, or a
    series whose starts all have fewer than ``minimum`` segments."""
    if "flow_error_note" in ds.attrs:
        return ds
    differ = [k for k in FLOW_SERIES_CASE_KEYS
              if k in ds.attrs and k in flow_series.attrs
              and not math.isclose(float(ds.attrs[k]), float(flow_series.attrs[k]), rel_tol=1e-9)]
    missing = [k for k in FLOW_SERIES_CASE_KEYS if k not in flow_series.attrs]
    if differ or missing:
        raise ValueError(
            f"flow series {flow_series.attrs.get('flow_series_source', '')} is not of case "
            f"{ds.attrs.get('case', '?')}: " + "; ".join(
                [f"{k} {flow_series.attrs[k]} against {ds.attrs[k]}" for k in differ]
                + [f"{k} not recorded" for k in missing]))
    n_bins = ds.sizes["y"]
    if flow_series.sizes["y"] < n_bins:
        raise ValueError(f"flow series {flow_series.attrs.get('flow_series_source', '')} has "
                         f"{flow_series.sizes['y']} bins, the fields {n_bins}")
    window = production_window_segments(ds)
    if not math.isfinite(window) or window <= 0:
        return ds
    variances, used, relaxations = [], [], []
    for start in flow_series["start"].values:
        one = flow_series.sel(start=start).isel(y=slice(0, n_bins)).assign_coords(y=ds["y"].values)
        errors, relaxation = _flow_window_errors(one, window, span, minimum)
        if errors:
            variances.append({name: values ** 2 for name, values in errors.items()})
            used.append(str(start))
            relaxations.append(relaxation)
    if not variances:
        return ds
    with warnings.catch_warnings():  # a bin no start measures stays NaN (its block error)
        warnings.simplefilter("ignore", RuntimeWarning)
        pooled = {name: np.sqrt(np.nanmean([v[name] for v in variances], axis=0))
                  for name in variances[0]}
    out = ds.copy()
    source = flow_series.attrs.get("flow_series_source", "another run of the case")
    kept = _apply_flow_errors(out, pooled, (
        f"error of a production mean of this case from the segment series of {source} "
        "(statistical inefficiency per bin; analysis.fields.steady_errors.with_flow_errors_from)"))
    trend = "; ".join(f"{start}: {_trend_words(r, 'its kinetic energy')}"
                      for start, r in zip(used, relaxations))
    out.attrs["flow_error_note"] = (
        f"v_x, shear rate and phi errors borrowed: the error of a {window:.3g}-segment mean of "
        f"this case from the segment series of {source}, not of the run that made these means "
        f"(the last {span} segments of each start, {trend}; the mean of their variances); bins "
        f"kept at their block errors: {', '.join(kept)}; block errors in <name>_block_stderr")
    out.attrs["flow_errors_borrowed_from"] = source
    return out
