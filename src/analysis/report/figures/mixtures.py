"""Figures of the mixtures (§4.2): their profiles over a sweep of θ (fig 6) and of m_H
(fig 10), the effective temperature T_E = cπηD beside T_K (figs 9, 11) and the segregation
check of eq. 3.29, [f(1−f)]⁻¹ df/dy against 1/T_E (figs 13, 14)."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import xarray as xr

from analysis.core import paper
from analysis.core.formatting import plus_minus
from analysis.report.figures.common import (
    LABEL,
    below_free_surface,
    case_colours,
    case_label,
    case_style,
    log_axis,
    panels,
    plot_profile,
    save_figure,
)


def plot_mixture_profiles(datasets, path, vary="theta_deg", *, surface_ratio: float) -> str:
    """Fig 6: v_x (heavy symbols, light lines), f, φ, τ_xy, γ̇, η of a sweep of mixtures."""
    names = ["velocity_x", "heavy_fraction", "packing_fraction", "shear_stress", "shear_rate", "viscosity"]
    fig, axes = panels(len(names))
    colours = case_colours(len(datasets))
    for ds, colour in zip(datasets, colours):
        label = case_label(ds, vary)
        style = case_style(ds, colour)
        keep = below_free_surface(ds, surface_ratio)
        axes[0].plot(ds["velocity_x_light"].values[keep], ds["y"].values[keep], color=style["color"],
                     ls=style["linestyle"], lw=1)
        plot_profile(axes[0], ds, "velocity_x_heavy", colour, surface_ratio, label=label, line=False)
        for ax, name in zip(axes[1:], names[1:]):
            plot_profile(ax, ds, name, colour, surface_ratio, label=label)
    for ax, name, tag in zip(axes, names, "abcdef"):
        ax.set_xlabel(LABEL[name])
        ax.set_title(f"({tag})")
    log_axis(axes[5])
    axes[0].set_ylabel(LABEL["y"])
    axes[0].legend(loc="best", title="heavy: symbols, light: lines")
    fig.suptitle("Mixture profiles (analogue of fig 6)")
    return save_figure(fig, path)


def plot_effective_temperature(temperatures: xr.Dataset, cases, path, vary="theta_deg", figure="9", *,
                               surface_ratio: float) -> str:
    """Figs 9/11: T_E(y), T_E and T_K against y, and T_E/T_K with the paper's 10–100 band."""
    fig, axes = panels(3)
    names = [str(ds.attrs["case"]) for ds in cases]
    for ds, name, colour in zip(cases, names, case_colours(len(cases))):
        t = temperatures.sel(case=name)
        t.attrs.update(ds.attrs)
        label = case_label(ds, vary)
        plot_profile(axes[0], t, "effective_temperature", colour, surface_ratio, label=label)
        plot_profile(axes[1], t, "effective_temperature", colour, surface_ratio, label=rf"$T_E$ {label}", filled=False)
        plot_profile(axes[1], t, "granular_temperature", colour, surface_ratio, label=rf"$T_K$ {label}", marker="s", line=False)
        plot_profile(axes[2], t, "temperature_ratio", colour, surface_ratio, label=label)
    low, high = paper.TEMPERATURE_RATIO_RANGE.value
    axes[2].axvspan(low, high, color="0.85", zorder=0, label=f"paper: {low:g}-{high:g}")
    log_axis(axes[1])
    log_axis(axes[2])
    axes[0].set_xlabel(LABEL["effective_temperature"])
    axes[1].set_xlabel(r"$T_E$ (open), $T_K$ (filled) [$m_L g d$]")
    axes[2].set_xlabel(LABEL["temperature_ratio"])
    axes[0].set_ylabel(LABEL["y"])
    for ax, tag in zip(axes, "abc"):
        ax.set_title(f"({tag})")
        ax.legend(fontsize=6)
    fig.suptitle(f"Effective temperature $T_E = c\\pi\\eta D$ and $T_K$ (analogue of fig {figure}); "
                 f"c: {temperatures.attrs.get('drag_coefficient_model', '')}", fontsize=8)
    return save_figure(fig, path)


def plot_mass_ratio_profiles(datasets, path, *, surface_ratio: float) -> str:
    """Fig 10: f, η and D for a sweep over m_H."""
    fig, axes = plt.subplots(1, 3, figsize=(10, 3.8), sharey=True)
    for ds, colour in zip(datasets, case_colours(len(datasets))):
        label = case_label(ds, "mass_ratio")
        plot_profile(axes[0], ds, "heavy_fraction", colour, surface_ratio, label=label)
        plot_profile(axes[1], ds, "viscosity", colour, surface_ratio, label=label)
        plot_profile(axes[2], ds, "diffusivity_light", colour, surface_ratio, label=label + r" $D_L$", filled=False)
        plot_profile(axes[2], ds, "diffusivity_heavy", colour, surface_ratio, label=label + r" $D_H$", marker="s", line=False)
    for ax, name, tag in zip(axes, ("heavy_fraction", "viscosity", "diffusivity"), "abc"):
        ax.set_xlabel(LABEL[name])
        ax.set_title(f"({tag})")
    log_axis(axes[1])
    axes[0].set_ylabel(LABEL["y"])
    axes[0].legend()
    axes[2].legend(fontsize=6)
    fig.suptitle("Mixtures of different mass ratio (analogue of fig 10)")
    return save_figure(fig, path)


def plot_segregation_check(check: xr.Dataset, cases, path, vary="theta_deg", figure="13") -> str:
    """Figs 13/14: [f(1−f)]⁻¹ df/dy against 1/T_E; theory lines solid, fitted slopes dashed."""
    fig, ax = plt.subplots(figsize=(5.6, 4.4))
    x_top = 0.0
    for ds, colour in zip(cases, case_colours(len(cases))):
        name = str(ds.attrs["case"])
        row = check.sel(case=name)
        x, xe = row["inverse_effective_temperature"].values, row["inverse_effective_temperature_stderr"].values
        g, ge = row["segregation_gradient"].values, row["segregation_gradient_stderr"].values
        used = row["used"].fillna(0).values == 1
        style = case_style(ds, colour)
        label = case_label(ds, vary)
        ax.errorbar(x[used], g[used], xerr=xe[used], yerr=ge[used], fmt="o", ms=4, capsize=1.5,
                    color=style["color"], label=f"{label} (fitted bins)")
        other = ~used & np.isfinite(x) & np.isfinite(g)
        if other.any():
            ax.plot(x[other], g[other], "o", ms=3.5, mfc="white", color=style["color"], alpha=0.7)
        if used.any():
            x_top = max(x_top, float(np.nanmax(x[used])))
        xs = np.linspace(0, max(x_top, 1e-6) * 1.1, 20)
        theory = float(row["theory_slope"])
        ax.plot(xs, theory * xs, color=style["color"], lw=1.2,
                label=rf"theory $-(m_H-1)\cos\theta$ = {theory:.3g}")
        fitted, fitted_err = float(row["fitted_slope"]), float(row["fitted_slope_stderr"])
        if np.isfinite(fitted):
            drag = (float(row["slope_ratio_drag_stderr"]) * abs(theory)
                    if "slope_ratio_drag_stderr" in row else np.nan)
            from_c = f" (± {drag:.3f} from c)" if np.isfinite(drag) else ""
            ax.plot(xs, fitted * xs, color=style["color"], lw=1, ls="--",
                    label=f"fitted slope {plus_minus(fitted, fitted_err, 3)}{from_c}")
    if x_top == 0.0:
        ax.text(0.5, 0.9, f"no bulk bin with {check.attrs['heavy_fraction_limit']:g} < f < "
                f"{1 - check.attrs['heavy_fraction_limit']:g}", transform=ax.transAxes, ha="center", color="0.3")
    ax.axhline(0, color="k", lw=0.4)
    ax.set_xlabel(r"$1/T_E$ [$(m_L g d)^{-1}$]")
    ax.set_ylabel(r"$[f(1-f)]^{-1}\,df/dy$ [$d^{-1}$]")
    ax.legend(fontsize=6)
    ax.set_title(f"Segregation check, eq. 3.29 (analogue of fig {figure}); open: bins not fitted")
    return save_figure(fig, path)
