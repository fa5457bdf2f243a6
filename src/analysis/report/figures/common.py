"""What every figure of the report shares: the matplotlib style, axis labels, panel grids,
log axes, case labels and styles, the profile plot and saving.

Conventions: y (height above the base, in d) is the vertical axis of every profile, as in
the paper; all quantities are in the units of table 1 (mass m_L, length d, time (d/g)^½).
DEM data are symbols (error bars: block-average standard errors), model lines are lines.
Cases that did not reach a steady state are drawn grey and dashed and labelled with their
status; they are never left out silently.  Bins above the free surface (φ < surface_ratio ·
φ_bulk, :mod:`analysis.fields.bulk_region`, with the scene's ``analysis.surface_ratio``) are not
drawn in the profiles: their γ̇ and η are artefacts of the one-sided difference with the
empty bin above.
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import xarray as xr
from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

from analysis.fields.bulk_region import free_surface_height
from analysis.fields.finished_cases import is_steady, steady_state_status

#: axis label of each variable, with its table-1 unit
LABEL = {
    "y": r"$y$ [$d$]",
    "velocity_x": r"$v_x$ [$(gd)^{1/2}$]",
    "packing_fraction": r"$\phi$",
    "heavy_fraction": r"$f$",
    "shear_stress": r"$\tau_{xy}$ [$m_L g/d^2$]",
    "shear_rate": r"$\dot\gamma$ [$(g/d)^{1/2}$]",
    "viscosity": r"$\eta$ [$m_L (g/d^3)^{1/2}$]",
    "diffusivity": r"$D$ [$d\,(gd)^{1/2}$]",
    "inertial_number": r"$I$",
    "effective_temperature": r"$T_E$ [$m_L g d$]",
    "granular_temperature": r"$T_K$ [$m_L g d$]",
    "temperature_ratio": r"$T_E/T_K$",
}
#: resolution of the report's PNGs: the report pane shows a figure about 1100 px wide, so a
#: 10-inch figure at 150 dpi is shown near its own size and 9-pt text stays readable
FIGURE_DPI = 150
#: profile panels per row (wider rows are shrunk in the report pane until unreadable)
PANELS_PER_ROW = 3
plt.rcParams.update({"font.size": 9, "axes.titlesize": 9, "legend.fontsize": 7,
                     "figure.dpi": FIGURE_DPI, "savefig.dpi": FIGURE_DPI})


def save_figure(fig, path) -> str:
    """Write ``fig`` to ``path`` (PNG, tight bounding box), close it, return the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, bbox_inches="tight")
    plt.close(fig)
    return str(path)


def panels(n: int, cols: int = PANELS_PER_ROW, width: float = 3.4, height: float = 3.4,
           sharey: bool = True, ylabel: str | None = LABEL["y"]):
    """``n`` panels, at most ``cols`` to a row (each ``width`` x ``height`` inches, constrained
    layout), as a flat list of axes (unused grid cells removed); ``ylabel`` on each row's
    first panel (profiles: y)."""
    cols = min(n, cols)
    rows = -(-n // cols)
    fig, grid = plt.subplots(rows, cols, figsize=(width * cols, height * rows), sharey=sharey,
                             squeeze=False, layout="constrained")
    axes = list(grid.ravel())
    for ax in axes[n:]:
        ax.remove()
    if ylabel:
        for row in grid:
            row[0].set_ylabel(ylabel)
    return fig, axes[:n]


def log_axis(ax, which: str = "x") -> None:
    """Log scale with readable ticks (1, 2, 5 × 10^n labelled as plain numbers)."""
    axis = ax.xaxis if which == "x" else ax.yaxis
    (ax.set_xscale if which == "x" else ax.set_yscale)("log")
    low, high = ax.dataLim.intervalx if which == "x" else ax.dataLim.intervaly
    decades = math.log10(high / low) if low > 0 and high > low else 1.0
    axis.set_major_locator(LogLocator(base=10, subs=(1.0, 2.0, 5.0) if decades < 2.5 else (1.0,)))
    axis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:.3g}"))
    axis.set_minor_formatter(NullFormatter())


def loglog(ax) -> None:
    """Both axes logarithmic, with the ticks of :func:`log_axis`."""
    log_axis(ax, "x")
    log_axis(ax, "y")


def no_data(ax, message: str) -> None:
    """An empty panel that says why it is empty."""
    ax.text(0.5, 0.5, message, ha="center", va="center", transform=ax.transAxes, fontsize=8,
            wrap=True, color="0.3")
    ax.set_xticks([])
    ax.set_yticks([])


def case_colours(n: int):
    """``n`` distinguishable colours: tab10 up to three, else viridis (ordered sweeps)."""
    cmap = plt.get_cmap("viridis" if n > 3 else "tab10")
    if n > 3:
        return [cmap(i / max(n - 1, 1) * 0.9) for i in range(n)]
    return [cmap(i) for i in range(n)]


def case_label(ds: xr.Dataset, vary: str | None = None) -> str:
    """Legend label of a case: the parameter ``vary`` of its sweep (all three without one;
    θ and μp for a base flow), and the steady-state status of a case that is not steady."""
    a = ds.attrs
    study = a.get("study", "")
    if study == "base":
        text = rf"$\theta$={a['theta_deg']:g}°, $\mu_p$={a.get('friction', float('nan')):g}"
    elif vary == "mass_ratio":
        text = rf"$m_H$={a['mass_ratio']:g}"
    elif vary == "heavy_fraction_total":
        text = rf"$f_T$={a['heavy_fraction_total']:g}"
    elif vary == "theta_deg":
        text = rf"$\theta$={a['theta_deg']:g}°"
    else:
        text = (rf"$\theta$={a['theta_deg']:g}°, $m_H$={a['mass_ratio']:g}, "
                rf"$f_T$={a.get('heavy_fraction_total', 0):g}")
    if not is_steady(ds):
        text += f" [{steady_state_status(ds)}]"
    return text


def case_style(ds, colour):
    """Line colour and style of a case: its colour, solid; grey and dashed if not steady."""
    if is_steady(ds):
        return {"color": colour, "linestyle": "-"}
    return {"color": "0.55", "linestyle": "--"}


def below_free_surface(ds, surface_ratio: float) -> np.ndarray:
    """Mask of the bins at or below the free surface of :mod:`analysis.fields.bulk_region` (φ falls
    below ``surface_ratio`` · φ_bulk, the scene's ``analysis.surface_ratio``).  φ is the
    fields' ``packing_fraction`` or a comparison's ``dem_packing_fraction``; without either,
    every bin."""
    y = ds["y"].values
    phi_name = "packing_fraction" if "packing_fraction" in ds else "dem_packing_fraction"
    if phi_name not in ds:
        return np.ones(y.shape, dtype=bool)
    surface = free_surface_height(y, ds[phi_name].values, surface_ratio)
    return y <= surface if np.isfinite(surface) else np.ones(y.shape, dtype=bool)


def plot_profile(ax, ds, name, colour, surface_ratio: float, label=None, marker="o", filled=True,
                 line=True, scale=1.0):
    """Profile of variable ``name`` of ``ds`` against y (x error bars from ``<name>_stderr``),
    bins above the free surface left out (:func:`below_free_surface`); ``filled`` symbols or
    open ones, joined by a line if ``line``, values times ``scale``."""
    keep = below_free_surface(ds, surface_ratio)
    y = ds["y"].values[keep]
    x = ds[name].values[keep] * scale
    err = ds[f"{name}_stderr"].values[keep] * abs(scale) if f"{name}_stderr" in ds else None
    style = case_style(ds, colour)
    face = style["color"] if filled else "white"
    ax.errorbar(x, y, xerr=err, fmt=marker, ms=3.5, mfc=face, mec=style["color"],
                ecolor=style["color"], elinewidth=0.7, capsize=1.5,
                linestyle=style["linestyle"] if line else "none", color=style["color"],
                lw=0.9, label=label)
