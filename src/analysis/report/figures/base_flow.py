"""Figures of the base flows of light particles (§4.1): the profiles of fig 3 and the
buoyancy of tables 3–4 (eq. 3.25), beside the paper's values."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import xarray as xr

from analysis.core import paper
from analysis.fits.buoyancy import reference_friction, reference_inclination
from analysis.report.figures.common import (
    LABEL,
    case_colours,
    case_label,
    log_axis,
    panels,
    plot_profile,
    save_figure,
)


def plot_base_flow(base_datasets, path, *, surface_ratio: float) -> str:
    """Fig 3: v_x, φ, τ_xy, γ̇, η of the light-particle base flows, one line per case."""
    names = ["velocity_x", "packing_fraction", "shear_stress", "shear_rate", "viscosity"]
    fig, axes = panels(len(names))
    cases = sorted(base_datasets, key=lambda d: (d.attrs.get("friction", 0), d.attrs["theta_deg"]))
    colours = case_colours(len(cases))
    for ds, colour in zip(cases, colours):
        for ax, name in zip(axes, names):
            plot_profile(ax, ds, name, colour, surface_ratio, label=case_label(ds))
    for ax, name, tag in zip(axes, names, "abcde"):
        ax.set_xlabel(LABEL[name])
        ax.set_title(f"({tag})")
    log_axis(axes[4])
    axes[0].set_ylabel(LABEL["y"])
    axes[0].legend(loc="upper left")
    fig.suptitle("Base flow of light particles (analogue of fig 3); bins above the free surface not drawn")
    return save_figure(fig, path)


def plot_buoyancy(buoyancy: xr.Dataset, path) -> str:
    """Tables 3–4 as a figure: F_b, F_n, F_t over cosθ against θ and against μp, with the paper."""
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.6))
    parts = (("total", "o", r"$F_b$", 0), ("normal", "s", r"$F_n$", 1), ("tangential", "^", r"$F_t$", 2))
    mu_ref = reference_friction(buoyancy["friction"].values)
    theta_ref = reference_inclination(buoyancy)
    status = buoyancy["steady_state_status"].values
    for ax, (axis_name, select, paper_table, ref_text) in zip(axes, (
            ("theta_deg", buoyancy["friction"].values == mu_ref, paper.BUOYANCY_TABLE3, rf"$\mu_p$ = {mu_ref:g}"),
            ("friction", buoyancy["theta_deg"].values == theta_ref, paper.BUOYANCY_TABLE4, rf"$\theta$ = {theta_ref:g}°"))):
        x = buoyancy[axis_name].values[select]
        for part, marker, label, k in parts:
            var = f"buoyancy_{part}_over_cos_theta"
            v, e = buoyancy[var].values[select], buoyancy[f"{var}_stderr"].values[select]
            colour = f"C{k}"
            steady = status[select] == "steady"
            ax.errorbar(x[steady], v[steady], yerr=e[steady], fmt=marker, color=colour, ms=5,
                        capsize=2, label=f"{label}/cosθ DEM")
            if (~steady).any():
                ax.errorbar(x[~steady], v[~steady], yerr=e[~steady], fmt=marker, color="0.6",
                            mfc="white", ms=5, capsize=2, label=f"{label} not steady")
            px = np.array(sorted(paper_table))
            pv = np.array([paper_table[t][k].value for t in px])
            pe = np.array([paper_table[t][k].error for t in px])
            ax.errorbar(px + (0.15 if axis_name == "theta_deg" else 0.03), pv, yerr=pe, fmt=marker,
                        mfc="white", color=colour, ms=5, capsize=2, alpha=0.7,
                        label=f"{label}/cosθ paper")
        ax.axhline(1.0, color="k", lw=0.7, ls=":")
        ax.axhline(0.0, color="k", lw=0.5)
        ax.set_xlabel(r"$\theta$ [°]" if axis_name == "theta_deg" else r"$\mu_p$")
        ax.set_ylabel(r"$F/\cos\theta$ [$m_L g$]")
        ax.set_title(("table 3 analogue, " if axis_name == "theta_deg" else "table 4 analogue, ") + ref_text)
    axes[0].legend(loc="center right", ncol=1)
    fig.suptitle("Buoyancy per particle over cosθ (theory eq. 3.25: F_b/cosθ = 1)")
    return save_figure(fig, path)
