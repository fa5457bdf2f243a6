"""Figures of the predictor (§4.3): the combined flow and segregation model (lines)
against the DEM (symbols) for each sweep (figs 15–17), and the approach to the segregated
state, DEM against the time-dependent model of eq. 3.21 (:mod:`analysis.comparison.transient`)."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from analysis.fields.finished_cases import is_steady
from analysis.report.figures.common import (
    LABEL,
    below_free_surface,
    case_colours,
    case_label,
    case_style,
    panels,
    save_figure,
)


def plot_prediction(cases, predictions, comparisons, path, vary="theta_deg", figure="15", *,
                    surface_ratio: float, calibrated=None) -> str:
    """Figs 15–17: I, φ, f, τ_xy, γ̇, v_x of the DEM (symbols) and the predictor (lines),
    with the model band (± the jackknife error from b and c, ``<name>_stderr`` of the
    prediction; :func:`analysis.comparison.steady.predict_with_band`) shaded, and in the f
    panel the model's f at the DEM's own weight above each bin (crosses;
    :func:`analysis.comparison.steady.predicted_on_dem_weight`).  ``calibrated``: the same
    predictor with this DEM's fitted rheology (by case; dotted lines), beside table 2's."""
    calibrated = calibrated or {}
    names = ["inertial_number", "packing_fraction", "heavy_fraction", "shear_stress", "shear_rate", "velocity_x"]
    fig, axes = panels(len(names))
    for ds, colour in zip(cases, case_colours(len(cases))):
        name = str(ds.attrs["case"])
        pred, comp = predictions.get(name), comparisons.get(name)
        style = case_style(ds, colour)
        label = case_label(ds, vary)
        for ax, var in zip(axes, names):
            if comp is not None:
                keep = below_free_surface(comp, surface_ratio)
                y = comp["y"].values[keep]
                ax.errorbar(comp[f"dem_{var}"].values[keep], y, xerr=comp[f"dem_{var}_stderr"].values[keep],
                            fmt="o", ms=3.2, color=style["color"], mfc=style["color"] if is_steady(ds) else "white",
                            elinewidth=0.6, capsize=1, linestyle="none", label=f"DEM {label}")
                on_weight = comp.get(f"predicted_{var}_on_dem_weight")
                if on_weight is not None:
                    ax.plot(on_weight.values[keep], y, "x", ms=3.5, mew=0.8, color=style["color"],
                            label=f"model at the DEM's M/M(0) {label}")
            if pred is not None:
                ax.plot(pred[var].values, pred["y"].values, color=style["color"], lw=1.2,
                        ls=style["linestyle"], label=f"model {label}")
                other = calibrated.get(name)
                if other is not None:
                    ax.plot(other[var].values, other["y"].values, color=style["color"], lw=1.0,
                            ls=":", label=f"model, fitted rheology {label}")
                band = pred.get(f"{var}_stderr")
                if band is not None and np.nanmax(np.nan_to_num(band.values)) > 0:
                    ax.fill_betweenx(pred["y"].values, pred[var].values - band.values,
                                     pred[var].values + band.values, color=style["color"], alpha=0.2, lw=0)
    for ax, var, tag in zip(axes, names, "abcdef"):
        ax.set_xlabel(LABEL[var])
        ax.set_title(f"({tag})")
    axes[0].set_ylabel(LABEL["y"])
    axes[2].legend(fontsize=6, loc="best")
    first = next(iter(comparisons.values()), None)
    shown = [comparisons[str(ds.attrs["case"])] for ds in cases if str(ds.attrs["case"]) in comparisons]
    c_values = ", ".join(f"{comp.attrs['c']:.3g}" for comp in shown) or "-"
    coeff = (f"b = {first.attrs['b']:.4g}, c = {c_values} at each case's bulk φ"
             f"\n(c: {first.attrs.get('drag_coefficient_model', '')})"
             f"\nshaded: {first.attrs.get('band_note', 'no model band')}"
             + ("; ×: the model's f at the DEM's own weight above each bin, M/M(0) (its φ(y) taken out)"
                if "predicted_heavy_fraction_on_dem_weight" in first else "")
             if first is not None else "")
    if calibrated:
        coeff += "\ndotted: the predictor with this DEM's fitted μ(I), φ(I), a (fits/rheology.json) instead of table 2"
    fig.suptitle(f"Predictor (lines) against DEM (symbols), analogue of fig {figure}; {coeff}", fontsize=8)
    return save_figure(fig, path)


def plot_transient(rows, path) -> str:
    """The approach to the segregated state: Δy(t) of every equilibration history of the
    mixtures (symbols) and of the time-dependent model from the same first segment (lines),
    with the relaxation times τ of both (:mod:`analysis.comparison.transient`)."""
    fig, ax = plt.subplots(figsize=(7.5, 4.5))
    for row, colour in zip(rows, case_colours(len(rows))):
        label = f"{row['case']} {row['start']}"
        ax.plot(row["time"], row["dem_separation"], "o", ms=3, color=colour,
                label=f"DEM {label}: tau = {row['dem_relaxation_time']:.3g}")
        ax.plot(row["time"], row["model_separation"], "-", lw=1.2, color=colour,
                label=f"model: tau = {row['model_relaxation_time']:.3g} "
                      f"(ratio {row['relaxation_time_ratio']:.2f})")
    ax.set_xlabel(r"$t$ since the inclination was set [$(d/g)^{1/2}$]")
    ax.set_ylabel(r"$\Delta y = \bar y_L - \bar y_H$ [$d$]")
    if rows:
        ax.legend(fontsize=6, loc="best")
        ratios = np.array([r["relaxation_time_ratio"] for r in rows], dtype=float)
        median = (f"{np.median(ratios[np.isfinite(ratios)]):.2f}" if np.isfinite(ratios).any()
                  else "not determined (histories shorter than their relaxation)")
        ax.set_title(f"DEM against eq. 3.21 from the same start (b = {rows[0]['b']:.4g}); "
                     f"median tau_DEM / tau_model = {median}", fontsize=8)
    else:
        ax.text(0.5, 0.5, "no mixture with an equilibration history", ha="center",
                transform=ax.transAxes)
    return save_figure(fig, path)
