"""Figures of the self-diffusion in the mixtures (§4.2): the y mean square displacement by
starting bin (fig 7), D_L and D_H against y (fig 8), and D against γ̇ with the fitted b of
D = b γ̇ (eq. 3.24) beside D_H against D_L (fig 12)."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import xarray as xr

from analysis.core import paper
from analysis.core.formatting import plus_minus
from analysis.fields.msd import strain_window_starts_ends
from analysis.report.figures.common import (
    LABEL,
    case_colours,
    case_label,
    no_data,
    plot_profile,
    save_figure,
)


def plot_mean_square_displacement(ds: xr.Dataset | None, path, species="heavy") -> str:
    """Fig 7: y mean square displacement of heavy particles against lag, per starting bin."""
    fig, ax = plt.subplots(figsize=(5.2, 4))
    name = f"mean_square_displacement_{species}"
    if ds is None or name not in ds:
        no_data(ax, "no mixture case with a mean square displacement")
        return save_figure(fig, path)
    lag = ds["lag_time"].values
    msd = ds[name].values
    good = [j for j in range(msd.shape[1]) if np.isfinite(msd[1:, j]).all()]
    colours = case_colours(len(good))
    fit_start = float(ds.attrs.get("msd_fit_start", 0.0))
    window = ds.attrs.get("msd_strain_window")
    if window is not None:  # each bin's own lags: strain window[0] <= shear rate * lag <= window[1]
        starts, ends = strain_window_starts_ends(ds["shear_rate"].values, *np.asarray(window, dtype=float))
    for j, colour in zip(good, colours):
        y = float(ds["y"].values[j])
        ax.plot(lag, msd[:, j], "o-", ms=2.5, lw=0.8, color=colour, label=f"y = {y:g}")
        d = ds[f"diffusivity_{species}"].values[j]
        if np.isfinite(d):
            sel = lag >= fit_start if window is None else (lag >= starts[j]) & (lag <= ends[j] + 1e-9)
            intercept = np.mean(msd[sel, j] - 2 * d * lag[sel])
            ax.plot(lag[sel], intercept + 2 * d * lag[sel], color=colour, lw=0.6, ls=":")
    if window is None:
        ax.axvline(fit_start, color="0.5", lw=0.6, ls="--")
    fitted = (f"t ≥ {fit_start:g}" if window is None
              else f"each bin's strain {window[0]:g} ≤ γ̇t ≤ {window[1]:g}")
    ax.set_xlabel(r"$t$ [$(d/g)^{1/2}$]")
    ax.set_ylabel(r"$\langle (y - y_0)^2 \rangle$ [$d^2$]")
    ax.legend(ncol=2, fontsize=6)
    ax.set_title(f"MSD of {species} particles by starting bin, {case_label(ds)}\n"
                 f"(analogue of fig 7; dotted: D = ½ slope fitted for {fitted})")
    return save_figure(fig, path)


def plot_diffusivity_profiles(datasets, path, vary="theta_deg", *, surface_ratio: float) -> str:
    """Fig 8: D_L (open) and D_H (filled) against y for a sweep of mixtures."""
    fig, ax = plt.subplots(figsize=(4.8, 4.2))
    for ds, colour in zip(datasets, case_colours(len(datasets))):
        plot_profile(ax, ds, "diffusivity_light", colour, surface_ratio, label=case_label(ds, vary) + r" $D_L$", filled=False, marker="o")
        plot_profile(ax, ds, "diffusivity_heavy", colour, surface_ratio, label=case_label(ds, vary) + r" $D_H$", filled=True, marker="s", line=False)
    ax.set_xlabel(LABEL["diffusivity"])
    ax.set_ylabel(LABEL["y"])
    ax.legend(fontsize=6)
    ax.set_title("Self-diffusivity against height (analogue of fig 8)")
    return save_figure(fig, path)


def plot_diffusivity_shear_rate(diffusivity: xr.Dataset, path) -> str:
    """Fig 12: D against γ̇ (open light, filled heavy) with the fitted b and the paper's 0.041;
    and D_H against D_L."""
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    ax = axes[0]
    markers = {m: mk for m, mk in zip(sorted(set(diffusivity["mass_ratio"].values.tolist())), "osv^D<>p")}
    x, xe = diffusivity["shear_rate"].values, diffusivity["shear_rate_stderr"].values
    d, de = diffusivity["diffusivity"].values, diffusivity["diffusivity_stderr"].values
    for m, marker in markers.items():
        for species, filled in (("light", False), ("heavy", True)):
            sel = (diffusivity["mass_ratio"].values == m) & (diffusivity["species"].values == species)
            if sel.any():
                ax.errorbar(x[sel], d[sel], xerr=xe[sel], yerr=de[sel], fmt=marker, ms=4,
                            mfc="C0" if filled else "white", color="C0", elinewidth=0.5, capsize=1,
                            label=rf"$D_{{{species[0].upper()}}}$, $m_H$={m:g}")
    if "flagged_shear_rate" in diffusivity and diffusivity.sizes.get("flagged_point", 0):
        ax.plot(diffusivity["flagged_shear_rate"].values, diffusivity["flagged_diffusivity"].values,
                "x", color="0.55", label="cases without a steady state (not fitted)")
        x_all = np.concatenate([x, diffusivity["flagged_shear_rate"].values])
    else:
        x_all = x
    b, b_err = diffusivity.attrs["b"], diffusivity.attrs["b_stderr"]
    top = float(np.nanmax(x_all)) * 1.1 if x_all.size and np.isfinite(x_all).any() else 1.0
    xs = np.linspace(0, top, 20)
    if np.isfinite(b):
        ax.plot(xs, b * xs, "C1", label=f"pooled fit: b = {plus_minus(b, b_err, 4)}")
        ax.fill_between(xs, (b - b_err) * xs, (b + b_err) * xs, color="C1", alpha=0.25, lw=0)
    else:
        no_data(ax, "no bulk bins to fit")
    subset_b = diffusivity.attrs.get("b_paper_subset", np.nan)
    if np.isfinite(subset_b):
        ax.plot(xs, subset_b * xs, "C3--",
                label=f"paper's subset (θ 25°, m_H 1.5-3): b = "
                      f"{plus_minus(subset_b, diffusivity.attrs.get('b_paper_subset_stderr', np.nan), 4)}")
    b_paper = paper.DIFFUSIVITY_SLOPE.value
    ax.plot(xs, b_paper * xs, "k:", label=f"paper: b = {b_paper:g}")
    ax.set_xlabel(LABEL["shear_rate"])
    ax.set_ylabel(LABEL["diffusivity"])
    ax.set_xlim(left=0)
    ax.set_ylim(bottom=0)
    ax.legend(fontsize=6)
    ax.set_title(r"(a) $D = b\dot\gamma$ over the bulk bins (analogue of fig 12)")
    ax = axes[1]
    dl, dle = diffusivity["pair_diffusivity_light"].values, diffusivity["pair_diffusivity_light_stderr"].values
    dh, dhe = diffusivity["pair_diffusivity_heavy"].values, diffusivity["pair_diffusivity_heavy_stderr"].values
    if dl.size:
        ax.errorbar(dl, dh, xerr=dle, yerr=dhe, fmt="o", ms=4, capsize=1, color="C2")
        top = float(np.nanmax(np.concatenate([dl, dh]))) * 1.1
        ax.plot([0, top], [0, top], "k:", label=r"$D_H = D_L$")
        k, ke = diffusivity.attrs["species_ratio"], diffusivity.attrs["species_ratio_stderr"]
        if np.isfinite(k):
            ax.plot([0, top], [0, k * top], "C2", label=rf"fit $D_H = k D_L$, k = {plus_minus(k, ke, 3)}")
        ax.set_xlim(0, top)
        ax.set_ylim(0, top)
        ax.legend(fontsize=7)
    else:
        no_data(ax, "no bulk bin of a steady case holds both species")
    ax.set_xlabel(r"$D_L$ [$d\,(gd)^{1/2}$]")
    ax.set_ylabel(r"$D_H$ [$d\,(gd)^{1/2}$]")
    ax.set_title(r"(b) $D_H$ against $D_L$ in the mixed bins")
    return save_figure(fig, path)
