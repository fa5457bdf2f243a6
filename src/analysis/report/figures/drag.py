"""Figures of the drag on heavy tracers (§4.1): (m_H − 1) cosθ against ηv with the fitted
slopes cπ (fig 4, eq. 3.28) and c against φ with the linear fit c(φ) (fig 5)."""

from __future__ import annotations

import math
import textwrap

import matplotlib.pyplot as plt
import numpy as np
import xarray as xr

from analysis.core import paper
from analysis.core.formatting import plus_minus
from analysis.report.figures.common import case_colours, save_figure

#: characters per line of the left-out caption (keeps the figure's width)
CAPTION_WIDTH = 110


def left_out_caption(drag: xr.Dataset) -> str:
    """One text line per inclination whose tracer cases were left out or whose c is missing:
    the note of the fit (:func:`analysis.fits.drag.left_out_text`: each case and why)."""
    lines = [textwrap.fill(f"θ = {theta:g}°: {note}", width=CAPTION_WIDTH)
             for theta, note in zip(drag["inclination"].values, drag["note"].values) if str(note)]
    return "\n".join(lines)


def _caption(fig, drag: xr.Dataset) -> None:
    """The left-out cases and their reasons under the axes (nothing if every case is used)."""
    text = left_out_caption(drag)
    if text:
        fig.text(0.01, 0.005, text, fontsize=6, va="bottom", ha="left", color="0.25", wrap=True)
        fig.subplots_adjust(bottom=0.12 + 0.04 * text.count("\n"))


def _roles(drag: xr.Dataset) -> tuple[np.ndarray, np.ndarray]:
    """Masks of the window-check cases and of the cases drawn in fig 4 only (their height is
    not one of the c fit's), from :mod:`analysis.fits.drag`'s ``window_reference`` and reasons."""
    n = drag.sizes["tracer_case"]
    window = (np.array([bool(str(r)) for r in drag["window_reference"].values]) if "window_reference" in drag
              else np.zeros(n, bool))
    figure_only = np.array(["figure 4 only" in str(r) for r in drag["reason"].values]) & ~window
    return window, figure_only


def plot_drag(drag: xr.Dataset, path) -> str:
    """Fig 4: (m_H − 1) cosθ against η v per inclination, with the fitted slopes cπ."""
    fig, ax = plt.subplots(figsize=(5.5, 4.2))
    thetas = drag["inclination"].values
    colours = case_colours(len(thetas))
    x_max = 0.0
    for theta, colour, c_pi, c_pi_err in zip(thetas, colours, drag["c_pi"].values, drag["c_pi_stderr"].values):
        sel = drag["theta_deg"].values == theta
        used = sel & (drag["used"].values == 1)
        window, figure_only = _roles(drag)
        window, figure_only = sel & window, sel & figure_only
        left = sel & (drag["used"].values == 0) & ~window & ~figure_only
        x, xe = drag["viscosity_times_velocity"].values, drag["viscosity_times_velocity_stderr"].values
        y = drag["net_force"].values
        label = rf"$\theta$={theta:g}°: $c\pi$ = {plus_minus(c_pi, c_pi_err, 2)}"
        ax.errorbar(x[used], y[used], xerr=xe[used], fmt="o", color=colour, ms=4, capsize=2, label=label)
        if figure_only.any():
            heights = ", ".join(f"{h:g}" for h in sorted(set(drag["tracer_height"].values[figure_only])))
            ax.errorbar(x[figure_only], y[figure_only], xerr=xe[figure_only], fmt="s", mfc="white",
                        color=colour, ms=4, capsize=2, label=rf"$\theta$={theta:g}°: y0 = {heights} (not in c)")
        if window.any():
            ax.errorbar(x[window], y[window], xerr=xe[window], fmt="^", mfc="white", color=colour, ms=5,
                        capsize=2, label=rf"$\theta$={theta:g}°: longer window (check)")
        if left.any():
            ax.errorbar(x[left], y[left], xerr=xe[left], fmt="o", mfc="white", color="0.6", ms=4,
                        capsize=2, label=rf"$\theta$={theta:g}°: left out")
        finite = np.isfinite(x[sel])
        if finite.any():
            x_max = max(x_max, float(np.nanmax(np.abs(x[sel]) + np.nan_to_num(xe[sel]))))
        if np.isfinite(c_pi):
            xs = np.linspace(0, max(x_max, 1e-9), 20)
            ax.plot(xs, c_pi * xs, color=colour, lw=1)
    xs = np.linspace(0, max(x_max, 1e-9), 20)
    c_paper = paper.DRAG_COEFFICIENT.value
    ax.plot(xs, c_paper * math.pi * xs, "k:", lw=1, label=rf"$c = {c_paper:g}$ (paper, $c\pi$ = {c_paper * math.pi:.2f})")
    ax.set_xlabel(r"$\eta v$ [$m_L g / d$]")
    ax.set_ylabel(r"$(m_H - 1)\cos\theta$ [$m_L g$]")
    ax.axhline(0, color="k", lw=0.4)
    ax.axvline(0, color="k", lw=0.4)
    ax.legend(loc="upper left", fontsize=6 if len(thetas) > 3 else None)
    ax.set_title("Drag on heavy tracers (analogue of fig 4, eq. 3.28)")
    _caption(fig, drag)
    return save_figure(fig, path)


def plot_drag_coefficient(drag: xr.Dataset, coefficients: dict, path) -> str:
    """Fig 5: c against φ per inclination and the linear fit c(φ) with its 1σ band."""
    fig, ax = plt.subplots(figsize=(5.0, 3.8))
    phi, c, ce = (drag[k].values for k in ("packing_fraction_of_inclination", "c", "c_stderr"))
    ok = np.isfinite(c)
    ax.errorbar(phi[ok], c[ok], yerr=ce[ok], fmt="o", color="C0", capsize=2, label="DEM, one point per θ")
    for p, cv, t in zip(phi[ok], c[ok], drag["inclination"].values[ok]):
        ax.annotate(f"{t:g}°", (p, cv), textcoords="offset points", xytext=(4, 4), fontsize=7)
    fit = coefficients.get("c_of_phi")
    if fit and ok.sum() >= 2:
        xs = np.linspace(np.nanmin(phi[ok]) - 0.01, np.nanmax(phi[ok]) + 0.01, 50)
        line = fit["intercept"] + fit["slope"] * xs
        var = ((fit["intercept_stderr"] or 0) ** 2 + xs**2 * (fit["slope_stderr"] or 0) ** 2
               + 2 * xs * (fit["covariance"] or 0))
        band = np.sqrt(np.maximum(var, 0))
        ax.plot(xs, line, color="C1", label=rf"fit $c$ = {fit['intercept']:.3g} + ({fit['slope']:.3g}) $\phi$")
        ax.fill_between(xs, line - band, line + band, color="C1", alpha=0.25, lw=0, label=r"1$\sigma$ band")
        ax.fill_between(xs, line - 2 * band, line + 2 * band, color="C1", alpha=0.1, lw=0, label=r"2$\sigma$ band")
        interval = fit.get("slope_interval_2sigma")
        if interval and all(v is not None for v in interval):
            ax.text(0.02, 0.03, rf"d$c$/d$\phi$ = {plus_minus(fit['slope'], fit['slope_stderr'], 2)}"
                    f" (2σ: {interval[0]:.3g} to {interval[1]:.3g})", transform=ax.transAxes, fontsize=7)
    c_paper = paper.DRAG_COEFFICIENT.value
    ax.axhline(c_paper, color="k", ls=":", lw=1, label=f"c = {c_paper:g} (paper, Newtonian)")
    ax.set_xlabel(r"$\phi$ (at the tracer heights while recorded)")
    ax.set_ylabel(r"$c$")
    if not ok.any():
        ax.text(0.5, 0.7, "no inclination gave a c (reasons below)",
                transform=ax.transAxes, ha="center", color="0.3")
        ax.set_xlim(0.45, 0.62)
        ax.set_ylim(0, 6)
    ax.legend(loc="best")
    ax.set_title(r"Stokes coefficient $c$ against $\phi$ (analogue of fig 5)")
    _caption(fig, drag)
    return save_figure(fig, path)
