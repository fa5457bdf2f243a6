"""The approach to the segregated state: the DEM's Δy(t) against the time-dependent
continuum model, eq. (3.21) of §3 (:func:`analysis.continuum.evolve`), from the same start.

The paper states only the DEM's time to segregate from heavy-on-top (~3000 (d/g)^½ at
H = 25, §4.2); the model predicts the whole transient.  Here a mixture's equilibration
history (segment means of f(y) and of the segregation order parameter
Δy = ȳ_light − ȳ_heavy, :func:`analysis.fields.steady_state.separation`) is compared with
``evolve`` run from the DEM's own first segment (its f(y) on the model's cells, scaled to
the inventory f_T) over the same times, at the case's θ, m_H, f_T and the DEM layer's
height (its solid height over the model's φ, as in :func:`analysis.comparison.steady.predict_for_case`).

The DEM's Δy is scaled by (H/2)/ȳ, ȳ the segment's mean height of all flowing particles:
a layer that compacts after a spin-up at a steeper angle shrinks every height alike, which
changes Δy without any segregation (the model's layer has a fixed height H, ȳ = H/2).

The relaxation time of each is τ of a least-squares fit Δy(t) = Δy_∞ − A e^{−t/τ} over the
history (the same fit for both); their ratio τ_DEM / τ_model says how much faster (< 1) or
slower the DEM segregates than the model with the b and c given.
"""

from __future__ import annotations

import numpy as np
import xarray as xr
from scipy.optimize import brentq, curve_fit

from analysis.continuum import evolve, predict
from analysis.fields.steady_state import separation


def model_separation(f: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Δy of model profiles f(y) (uniform number density): ȳ_light − ȳ_heavy."""
    f = np.asarray(f, dtype=float)
    return separation(y, f, np.ones_like(f))


def _approach(t, final, amplitude, tau):
    return final - amplitude * np.exp(-t / tau)


def relaxation_time(t, separation) -> float:
    """τ of Δy(t) = Δy_∞ − A e^{−t/τ} fitted to ``separation``; NaN where the history does not
    determine it: the fit fails, τ exceeds the span of the history (not yet relaxed) or is
    shorter than two segments (not resolved)."""
    t, separation = np.asarray(t, dtype=float), np.asarray(separation, dtype=float)
    keep = np.isfinite(separation)
    t, separation = t[keep], separation[keep]
    if t.size < 4:
        return float("nan")
    guess = (separation[-1], separation[-1] - separation[0], max((t[-1] - t[0]) / 5, 1e-9))
    try:
        (_, _, tau), _ = curve_fit(_approach, t - t[0], separation, p0=guess, maxfev=20000)
    except RuntimeError:
        return float("nan")
    tau = abs(float(tau))
    spacing = float(np.median(np.diff(t))) if t.size > 1 else float("inf")
    if not 2 * spacing <= tau <= t[-1] - t[0]:
        return float("nan")
    return tau


def model_height(dem: xr.Dataset, b: float, c: float) -> float:
    """The DEM layer's height for the model: ∫φ dy over the model's φ."""
    a = dem.attrs
    solid = float((dem["packing_fraction"].fillna(0.0) * a["bin_width"]).sum())
    phi = float(predict(a["theta_deg"], a["mass_ratio"], a["heavy_fraction_total"],
                        a["layer_height_nominal"], b=b, c=c)["packing_fraction"].mean())
    return solid / phi


def initial_cells(f_dem, y_dem, height: float, heavy_fraction: float, n_cells: int) -> np.ndarray:
    """The DEM's first-segment f(y) on ``n_cells`` model cells over [0, H], scaled so that
    its mean is the inventory f_T (the model's layer holds exactly f_T heavy)."""
    y = (np.arange(n_cells) + 0.5) * height / n_cells
    good = np.isfinite(f_dem)
    base = np.clip(np.interp(y, np.asarray(y_dem)[good], np.asarray(f_dem)[good]), 0.0, 1.0)
    if not 0 < base.mean() < 1:
        raise ValueError("the DEM's first segment holds one species only")

    def inventory(scale):
        return np.clip(base * scale, 0.0, 1.0).mean() - heavy_fraction

    return np.clip(base * brentq(inventory, 1e-6, 1e6), 0.0, 1.0)


def compare_transient(dem: xr.Dataset, b: float, c: float, start: int | None = None,
                      n_cells: int = 200) -> dict:
    """DEM against model transient of one mixture.  ``start`` picks a bracket start (index
    along ``start``); by default the equilibration history of the fields file itself."""
    a = dem.attrs
    if start is None:
        t = dem["equilibration_time_axis"].values
        separation = dem["equilibration_separation"].values
        history = dem["equilibration_heavy_fraction"].values
        mean_height = (dem["equilibration_mean_height"].values
                       if "equilibration_mean_height" in dem else None)
    else:
        t = dem["bracket_segment_time"].values
        separation = dem["bracket_separation"].values[start]
        history = dem["bracket_heavy_fraction"].values[start]
        keep = np.isfinite(separation)
        t, separation, history = t[keep], separation[keep], history[keep]
        mean_height = (dem["bracket_mean_height"].values[start][keep]
                       if "bracket_mean_height" in dem else None)
    height = model_height(dem, b, c)
    if mean_height is not None:  # Δy at the model's layer height: a compacting layer's
        separation = separation * (0.5 * height) / mean_height  # heights all shrink alike
    theta, m_h, f_t = (float(a["theta_deg"]), float(a["mass_ratio"]),
                       float(a["heavy_fraction_total"]))
    y_first = dem["y"].values * (1.0 if mean_height is None else 0.5 * height / mean_height[0])
    initial = initial_cells(history[0], y_first, height, f_t, n_cells)
    model = evolve(theta, m_h, f_t, height, float(t[-1] - t[0]), initial, b=b, c=c,
                   times=t - t[0])
    model_dy = model_separation(model["heavy_fraction"].values, model["y"].values)
    tau_dem, tau_model = relaxation_time(t, separation), relaxation_time(t, model_dy)
    return {"time": t, "dem_separation": separation, "model_separation": model_dy,
            "height": height, "b": b, "c": c, "dem_relaxation_time": tau_dem,
            "model_relaxation_time": tau_model,
            "relaxation_time_ratio": tau_dem / tau_model if tau_model > 0 else float("nan"),
            "model_steady_separation": float(model_separation(
                model["steady_heavy_fraction"].values, model["y"].values))}


def histories(dem: xr.Dataset) -> list[tuple[str, int | None]]:
    """(label, start index) of every equilibration history of a mixture's fields file: each
    start of a bracket, else the one history."""
    if "start" in dem.dims:
        return [(str(s), i) for i, s in enumerate(dem["start"].values)]
    if "equilibration_separation" in dem:
        return [(str(dem.attrs.get("initial_arrangement", "start")), None)]
    return []


def transient_table(cases, b: float, c) -> tuple[xr.Dataset, list[dict]]:
    """Relaxation times of every history of the mixture ``cases`` and of the model from the
    same first segment (``transient.nc``), and the curves for the figure."""
    rows = []
    for dem in cases:
        for label, start in histories(dem):
            result = compare_transient(dem, b, c, start=start)
            result.update(case=str(dem.attrs["case"]), start=label,
                          steady_state_status=str(dem.attrs.get("steady_state_status", "")))
            rows.append(result)
    index = [f"{r['case']} {r['start']}" for r in rows]
    ds = xr.Dataset(
        {"dem_relaxation_time": ("history", [r["dem_relaxation_time"] for r in rows]),
         "model_relaxation_time": ("history", [r["model_relaxation_time"] for r in rows]),
         "relaxation_time_ratio": ("history", [r["relaxation_time_ratio"] for r in rows]),
         "model_height": ("history", [r["height"] for r in rows])},
        coords={"history": ("history", index)})
    ratios = np.array([r["relaxation_time_ratio"] for r in rows], dtype=float)
    ds.attrs.update({
        "b": float(b), "c": str(getattr(c, "description", c)),
        "definition": "tau of a fit Delta_y(t) = Delta_y_inf - A exp(-t/tau) to the DEM's "
                      "equilibration segments and to evolve() from the DEM's first segment",
        "median_relaxation_time_ratio": (float(np.median(ratios[np.isfinite(ratios)]))
                                         if np.isfinite(ratios).any() else float("nan"))})
    return ds, rows
