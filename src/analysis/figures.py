"""Figures of the report: analogues of the paper's figures 3–17 and the error-against-run-time
plots, drawn from the NetCDF outputs alone (no LAMMPS needed).

Conventions: y (height above the base, in d) is the vertical axis of every profile, as in
the paper; all quantities are in the units of table 1 (mass m_L, length d, time (d/g)^½).
DEM data are symbols (error bars: block-average standard errors), model lines are lines.
Cases that did not reach a steady state are drawn grey and dashed and labelled with their
status; they are never left out silently.  Bins above the free surface (φ < ½ φ_bulk,
:mod:`analysis.bulk_region`) are not drawn in the profiles: their γ̇ and η are artefacts of
the one-sided difference with the empty bin above.

Each ``plot_*`` function writes one PNG and returns its path.  The mixture cases are grouped
into the scene's sweeps as configured (``studies.mixture.sweeps``; the paper's are three
one-parameter sweeps through θ = 25°, m_H = 3, f_T = 0.5): over θ (figs 6, 8, 9, 13, 15),
over m_H (figs 10, 11, 14, 16) and over f_T (fig 17) — :func:`sweep_groups`.
"""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import xarray as xr  # noqa: E402

from .buoyancy import PAPER_TABLE3, PAPER_TABLE4, reference_friction, reference_inclination  # noqa: E402
from .bulk_region import free_surface_height  # noqa: E402
from .cases import is_steady, steady_state_status  # noqa: E402
from .convergence import MAIN_FIELDS  # noqa: E402
from .diffusivity_fit import PAPER_DIFFUSIVITY_SLOPE  # noqa: E402
from .drag import PAPER_DRAG_COEFFICIENT  # noqa: E402
from .effective_temperature import PAPER_TEMPERATURE_RATIO_RANGE  # noqa: E402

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


# ----------------------------------------------------------------------------- helpers
def _save(fig, path) -> str:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, bbox_inches="tight")
    plt.close(fig)
    return str(path)


def _panels(n: int, cols: int = PANELS_PER_ROW, width: float = 3.4, height: float = 3.4,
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


def _log_axis(ax, which: str = "x") -> None:
    """Log scale with readable ticks (1, 2, 5 × 10^n labelled as plain numbers)."""
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

    axis = ax.xaxis if which == "x" else ax.yaxis
    (ax.set_xscale if which == "x" else ax.set_yscale)("log")
    low, high = ax.dataLim.intervalx if which == "x" else ax.dataLim.intervaly
    decades = math.log10(high / low) if low > 0 and high > low else 1.0
    axis.set_major_locator(LogLocator(base=10, subs=(1.0, 2.0, 5.0) if decades < 2.5 else (1.0,)))
    axis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:.3g}"))
    axis.set_minor_formatter(NullFormatter())


def _loglog(ax) -> None:
    _log_axis(ax, "x")
    _log_axis(ax, "y")


def _no_data(ax, message: str) -> None:
    ax.text(0.5, 0.5, message, ha="center", va="center", transform=ax.transAxes, fontsize=8,
            wrap=True, color="0.3")
    ax.set_xticks([])
    ax.set_yticks([])


def _colours(n: int):
    cmap = plt.get_cmap("viridis" if n > 3 else "tab10")
    if n > 3:
        return [cmap(i / max(n - 1, 1) * 0.9) for i in range(n)]
    return [cmap(i) for i in range(n)]


def case_label(ds: xr.Dataset, vary: str | None = None) -> str:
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


def _style(ds, colour):
    if is_steady(ds):
        return {"color": colour, "linestyle": "-"}
    return {"color": "0.55", "linestyle": "--"}


def _below_surface(ds) -> np.ndarray:
    """Mask of the bins at or below the free surface (bins above it are not drawn)."""
    y = ds["y"].values
    phi_name = "packing_fraction" if "packing_fraction" in ds else "dem_packing_fraction"
    if phi_name not in ds:
        return np.ones(y.shape, dtype=bool)
    surface = free_surface_height(y, ds[phi_name].values)
    return y <= surface if np.isfinite(surface) else np.ones(y.shape, dtype=bool)


def _profile(ax, ds, name, colour, label=None, marker="o", filled=True, line=True, scale=1.0):
    keep = _below_surface(ds)
    y = ds["y"].values[keep]
    x = ds[name].values[keep] * scale
    err = ds[f"{name}_stderr"].values[keep] * abs(scale) if f"{name}_stderr" in ds else None
    style = _style(ds, colour)
    face = style["color"] if filled else "white"
    ax.errorbar(x, y, xerr=err, fmt=marker, ms=3.5, mfc=face, mec=style["color"],
                ecolor=style["color"], elinewidth=0.7, capsize=1.5,
                linestyle=style["linestyle"] if line else "none", color=style["color"],
                lw=0.9, label=label)


#: attribute of a mixture's fields file for each parameter of the mixture sweeps
SWEEP_ATTRIBUTES = {"theta_deg": "theta_deg", "mass_ratio": "mass_ratio",
                    "heavy_fraction": "heavy_fraction_total"}


def _point(ds) -> tuple[float, float, float]:
    return tuple(float(ds.attrs[attr]) for attr in SWEEP_ATTRIBUTES.values())


def sweep_groups(datasets, sweeps) -> dict[str, list[xr.Dataset]]:
    """Mixture cases of the scene's sweeps over θ, m_H and f_T (module docstring).

    ``sweeps`` are the scene's ``studies.mixture.sweeps`` blocks.  The sweep over a
    parameter is the union of the blocks in which that parameter takes several values and
    the other two one value each; a scene without such a block shows, for that parameter,
    all its cases.  Cases are matched to sweep points by their fields' attributes; each group
    is sorted by the parameter it varies.  Keys: ``theta_deg``, ``mass_ratio``,
    ``heavy_fraction_total`` (the attribute names).
    """
    groups = {}
    for key, attr in SWEEP_ATTRIBUTES.items():
        others = [k for k in SWEEP_ATTRIBUTES if k != key]
        points = set()
        for block in sweeps:
            if len(block[key]) > 1 and all(len(block[k]) == 1 for k in others):
                points.update(tuple(float(v) for v in p) for p in itertools.product(
                    *(block[k] for k in SWEEP_ATTRIBUTES)))
        members = [ds for ds in datasets if not points or _point(ds) in points]
        groups[attr] = sorted(members, key=lambda ds: float(ds.attrs[attr]))
    return groups


def reference_case(datasets, sweeps):
    """The case common to the scene's sweeps (the paper's θ = 25°, m_H = 3, f_T = 0.5), or the
    middle case of the θ sweep where the sweeps share no case."""
    groups = sweep_groups(datasets, sweeps)
    common = set.intersection(*({id(ds) for ds in group} for group in groups.values()))
    for ds in groups["theta_deg"]:
        if id(ds) in common:
            return ds
    return groups["theta_deg"][len(groups["theta_deg"]) // 2] if groups["theta_deg"] else None


# ----------------------------------------------------------------------------- fig 3, tables 3-4
def plot_base_flow(base_datasets, path) -> str:
    """Fig 3: v_x, φ, τ_xy, γ̇, η of the light-particle base flows, one line per case."""
    names = ["velocity_x", "packing_fraction", "shear_stress", "shear_rate", "viscosity"]
    fig, axes = _panels(len(names))
    cases = sorted(base_datasets, key=lambda d: (d.attrs.get("friction", 0), d.attrs["theta_deg"]))
    colours = _colours(len(cases))
    for ds, colour in zip(cases, colours):
        for ax, name in zip(axes, names):
            _profile(ax, ds, name, colour, label=case_label(ds))
    for ax, name, tag in zip(axes, names, "abcde"):
        ax.set_xlabel(LABEL[name])
        ax.set_title(f"({tag})")
    _log_axis(axes[4])
    axes[0].set_ylabel(LABEL["y"])
    axes[0].legend(loc="upper left")
    fig.suptitle("Base flow of light particles (analogue of fig 3); bins above the free surface not drawn")
    return _save(fig, path)


def plot_buoyancy(buoyancy: xr.Dataset, path) -> str:
    """Tables 3–4 as a figure: F_b, F_n, F_t over cosθ against θ and against μp, with the paper."""
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.6))
    parts = (("total", "o", r"$F_b$", 0), ("normal", "s", r"$F_n$", 1), ("tangential", "^", r"$F_t$", 2))
    mu_ref = reference_friction(buoyancy["friction"].values)
    theta_ref = reference_inclination(buoyancy)
    status = buoyancy["steady_state_status"].values
    for ax, (axis_name, select, paper, ref_text) in zip(axes, (
            ("theta_deg", buoyancy["friction"].values == mu_ref, PAPER_TABLE3, rf"$\mu_p$ = {mu_ref:g}"),
            ("friction", buoyancy["theta_deg"].values == theta_ref, PAPER_TABLE4, rf"$\theta$ = {theta_ref:g}°"))):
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
            px = np.array(sorted(paper))
            pv = np.array([paper[t][k][0] for t in px])
            pe = np.array([paper[t][k][1] for t in px])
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
    return _save(fig, path)


def _pm(value, err, digits=3):
    if value is None or not np.isfinite(value):
        return "n/a"
    if err is None or not np.isfinite(err):
        return f"{value:.{digits}f}"
    return f"{value:.{digits}f} ± {err:.{digits}f}"


def buoyancy_tables_html(buoyancy: xr.Dataset) -> str:
    """Tables 3 and 4, measured beside the paper, as an HTML fragment."""
    mu_ref = reference_friction(buoyancy["friction"].values)
    theta_ref = reference_inclination(buoyancy)
    parts = ("total", "normal", "tangential")

    def table(title, axis_name, select, paper, key_label):
        rows = []
        idx = np.flatnonzero(select)
        keys = sorted(set(buoyancy[axis_name].values[idx].tolist()) | set(paper))
        for key in keys:
            hit = [i for i in idx if buoyancy[axis_name].values[i] == key]
            cells = [f"<td>{key:g}</td>"]
            for k, part in enumerate(parts):
                var = f"buoyancy_{part}_over_cos_theta"
                if hit:
                    i = hit[0]
                    cells.append(f"<td>{_pm(buoyancy[var].values[i], buoyancy[var + '_stderr'].values[i])}</td>")
                else:
                    cells.append("<td>not simulated</td>")
                cells.append(f"<td>{paper[key][k][0]:.2f} ± {paper[key][k][1]:.2f}</td>" if key in paper else "<td>—</td>")
            status = buoyancy["steady_state_status"].values[hit[0]] if hit else ""
            cells.append(f"<td>{status}</td>")
            rows.append("<tr>" + "".join(cells) + "</tr>")
        head = (f"<tr><th>{key_label}</th>" + "".join(
            f"<th>{p} (DEM)</th><th>{p} (paper)</th>" for p in ("F_b/cosθ", "F_n/cosθ", "F_t/cosθ"))
            + "<th>status</th></tr>")
        return f"<h3>{title}</h3><table>{head}{''.join(rows)}</table>"

    t3 = table(f"Table 3 analogue (μp = {mu_ref:g})", "theta_deg",
               buoyancy["friction"].values == mu_ref, PAPER_TABLE3, "θ (deg)")
    t4 = table(f"Table 4 analogue (θ = {theta_ref:g}°)", "friction",
               buoyancy["theta_deg"].values == theta_ref, PAPER_TABLE4, "μp")
    note = ("<p>DEM: mean y contact force per particle over the bulk bins divided by cosθ, "
            f"± block-average standard error ({buoyancy.attrs.get('error_source', '')}). Paper ± as "
            "printed (probably a scatter, not a standard error).</p>")
    return html_page("Buoyancy (tables 3-4)", t3 + t4 + note)


# ----------------------------------------------------------------------------- figs 4-5
def plot_drag(drag: xr.Dataset, path) -> str:
    """Fig 4: (m_H − 1) cosθ against η v per inclination, with the fitted slopes cπ."""
    fig, ax = plt.subplots(figsize=(5.5, 4.2))
    thetas = drag["inclination"].values
    colours = _colours(len(thetas))
    x_max = 0.0
    for theta, colour, c_pi, c_pi_err in zip(thetas, colours, drag["c_pi"].values, drag["c_pi_stderr"].values):
        sel = drag["theta_deg"].values == theta
        used = sel & (drag["used"].values == 1)
        left = sel & (drag["used"].values == 0)
        x, xe = drag["viscosity_times_velocity"].values, drag["viscosity_times_velocity_stderr"].values
        y = drag["net_force"].values
        label = rf"$\theta$={theta:g}°: $c\pi$ = {_pm(c_pi, c_pi_err, 2)}"
        ax.errorbar(x[used], y[used], xerr=xe[used], fmt="o", color=colour, ms=4, capsize=2, label=label)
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
    ax.plot(xs, PAPER_DRAG_COEFFICIENT * math.pi * xs, "k:", lw=1, label=r"$c = 3$ (paper, $c\pi$ = 9.42)")
    ax.set_xlabel(r"$\eta v$ [$m_L g / d$]")
    ax.set_ylabel(r"$(m_H - 1)\cos\theta$ [$m_L g$]")
    ax.axhline(0, color="k", lw=0.4)
    ax.axvline(0, color="k", lw=0.4)
    ax.legend(loc="upper left")
    ax.set_title("Drag on heavy tracers (analogue of fig 4, eq. 3.28)")
    return _save(fig, path)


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
        ax.fill_between(xs, line - band, line + band, color="C1", alpha=0.25, lw=0)
    ax.axhline(PAPER_DRAG_COEFFICIENT, color="k", ls=":", lw=1, label="c = 3 (paper, Newtonian)")
    ax.set_xlabel(r"$\phi$ (base flow at the tracer heights)")
    ax.set_ylabel(r"$c$")
    if not ok.any():
        ax.text(0.5, 0.7, "no inclination gave a positive drag slope\n(tracers did not sink on average)",
                transform=ax.transAxes, ha="center", color="0.3")
        ax.set_xlim(0.45, 0.62)
        ax.set_ylim(0, 6)
    ax.legend(loc="best")
    ax.set_title(r"Stokes coefficient $c$ against $\phi$ (analogue of fig 5)")
    return _save(fig, path)


# ----------------------------------------------------------------------------- figs 6-14
def plot_mixture_profiles(datasets, path, vary="theta_deg") -> str:
    """Fig 6: v_x (heavy symbols, light lines), f, φ, τ_xy, γ̇, η of a sweep of mixtures."""
    names = ["velocity_x", "heavy_fraction", "packing_fraction", "shear_stress", "shear_rate", "viscosity"]
    fig, axes = _panels(len(names))
    colours = _colours(len(datasets))
    for ds, colour in zip(datasets, colours):
        label = case_label(ds, vary)
        style = _style(ds, colour)
        keep = _below_surface(ds)
        axes[0].plot(ds["velocity_x_light"].values[keep], ds["y"].values[keep], color=style["color"],
                     ls=style["linestyle"], lw=1)
        _profile(axes[0], ds, "velocity_x_heavy", colour, label=label, line=False)
        for ax, name in zip(axes[1:], names[1:]):
            _profile(ax, ds, name, colour, label=label)
    for ax, name, tag in zip(axes, names, "abcdef"):
        ax.set_xlabel(LABEL[name])
        ax.set_title(f"({tag})")
    _log_axis(axes[5])
    axes[0].set_ylabel(LABEL["y"])
    axes[0].legend(loc="best", title="heavy: symbols, light: lines")
    fig.suptitle("Mixture profiles (analogue of fig 6)")
    return _save(fig, path)


def plot_mean_square_displacement(ds: xr.Dataset | None, path, species="heavy") -> str:
    """Fig 7: y mean square displacement of heavy particles against lag, per starting bin."""
    fig, ax = plt.subplots(figsize=(5.2, 4))
    name = f"mean_square_displacement_{species}"
    if ds is None or name not in ds:
        _no_data(ax, "no mixture case with a mean square displacement")
        return _save(fig, path)
    lag = ds["lag_time"].values
    msd = ds[name].values
    good = [j for j in range(msd.shape[1]) if np.isfinite(msd[1:, j]).all()]
    colours = _colours(len(good))
    fit_start = float(ds.attrs.get("msd_fit_start", 0.0))
    for j, colour in zip(good, colours):
        y = float(ds["y"].values[j])
        ax.plot(lag, msd[:, j], "o-", ms=2.5, lw=0.8, color=colour, label=f"y = {y:g}")
        d = ds[f"diffusivity_{species}"].values[j]
        if np.isfinite(d):
            sel = lag >= fit_start
            intercept = np.mean(msd[sel, j] - 2 * d * lag[sel])
            ax.plot(lag[sel], intercept + 2 * d * lag[sel], color=colour, lw=0.6, ls=":")
    ax.axvline(fit_start, color="0.5", lw=0.6, ls="--")
    ax.set_xlabel(r"$t$ [$(d/g)^{1/2}$]")
    ax.set_ylabel(r"$\langle (y - y_0)^2 \rangle$ [$d^2$]")
    ax.legend(ncol=2, fontsize=6)
    ax.set_title(f"MSD of {species} particles by starting bin, {case_label(ds)}\n"
                 f"(analogue of fig 7; dotted: D = ½ slope fitted for t ≥ {fit_start:g})")
    return _save(fig, path)


def plot_diffusivity_profiles(datasets, path, vary="theta_deg") -> str:
    """Fig 8: D_L (open) and D_H (filled) against y for a sweep of mixtures."""
    fig, ax = plt.subplots(figsize=(4.8, 4.2))
    for ds, colour in zip(datasets, _colours(len(datasets))):
        _profile(ax, ds, "diffusivity_light", colour, label=case_label(ds, vary) + r" $D_L$", filled=False, marker="o")
        _profile(ax, ds, "diffusivity_heavy", colour, label=case_label(ds, vary) + r" $D_H$", filled=True, marker="s", line=False)
    ax.set_xlabel(LABEL["diffusivity"])
    ax.set_ylabel(LABEL["y"])
    ax.legend(fontsize=6)
    ax.set_title("Self-diffusivity against height (analogue of fig 8)")
    return _save(fig, path)


def plot_effective_temperature(temperatures: xr.Dataset, cases, path, vary="theta_deg", figure="9") -> str:
    """Figs 9/11: T_E(y), T_E and T_K against y, and T_E/T_K with the paper's 10–100 band."""
    fig, axes = _panels(3)
    names = [str(ds.attrs["case"]) for ds in cases]
    for ds, name, colour in zip(cases, names, _colours(len(cases))):
        t = temperatures.sel(case=name)
        t.attrs.update(ds.attrs)
        label = case_label(ds, vary)
        _profile(axes[0], t, "effective_temperature", colour, label=label)
        _profile(axes[1], t, "effective_temperature", colour, label=rf"$T_E$ {label}", filled=False)
        _profile(axes[1], t, "granular_temperature", colour, label=rf"$T_K$ {label}", marker="s", line=False)
        _profile(axes[2], t, "temperature_ratio", colour, label=label)
    axes[2].axvspan(*PAPER_TEMPERATURE_RATIO_RANGE, color="0.85", zorder=0, label="paper: 10-100")
    _log_axis(axes[1])
    _log_axis(axes[2])
    axes[0].set_xlabel(LABEL["effective_temperature"])
    axes[1].set_xlabel(r"$T_E$ (open), $T_K$ (filled) [$m_L g d$]")
    axes[2].set_xlabel(LABEL["temperature_ratio"])
    axes[0].set_ylabel(LABEL["y"])
    for ax, tag in zip(axes, "abc"):
        ax.set_title(f"({tag})")
        ax.legend(fontsize=6)
    fig.suptitle(f"Effective temperature $T_E = c\\pi\\eta D$ and $T_K$ (analogue of fig {figure}); "
                 f"c: {temperatures.attrs.get('drag_coefficient_model', '')}", fontsize=8)
    return _save(fig, path)


def plot_mass_ratio_profiles(datasets, path) -> str:
    """Fig 10: f, η and D for a sweep over m_H."""
    fig, axes = plt.subplots(1, 3, figsize=(10, 3.8), sharey=True)
    for ds, colour in zip(datasets, _colours(len(datasets))):
        label = case_label(ds, "mass_ratio")
        _profile(axes[0], ds, "heavy_fraction", colour, label=label)
        _profile(axes[1], ds, "viscosity", colour, label=label)
        _profile(axes[2], ds, "diffusivity_light", colour, label=label + r" $D_L$", filled=False)
        _profile(axes[2], ds, "diffusivity_heavy", colour, label=label + r" $D_H$", marker="s", line=False)
    for ax, name, tag in zip(axes, ("heavy_fraction", "viscosity", "diffusivity"), "abc"):
        ax.set_xlabel(LABEL[name])
        ax.set_title(f"({tag})")
    _log_axis(axes[1])
    axes[0].set_ylabel(LABEL["y"])
    axes[0].legend()
    axes[2].legend(fontsize=6)
    fig.suptitle("Mixtures of different mass ratio (analogue of fig 10)")
    return _save(fig, path)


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
        ax.plot(xs, b * xs, "C1", label=f"fit: b = {_pm(b, b_err, 4)}")
        ax.fill_between(xs, (b - b_err) * xs, (b + b_err) * xs, color="C1", alpha=0.25, lw=0)
    else:
        _no_data(ax, "no bulk bins to fit")
    ax.plot(xs, PAPER_DIFFUSIVITY_SLOPE * xs, "k:", label="paper: b = 0.041")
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
            ax.plot([0, top], [0, k * top], "C2", label=rf"fit $D_H = k D_L$, k = {_pm(k, ke, 3)}")
        ax.set_xlim(0, top)
        ax.set_ylim(0, top)
        ax.legend(fontsize=7)
    else:
        _no_data(ax, "no bulk bin of a steady case holds both species")
    ax.set_xlabel(r"$D_L$ [$d\,(gd)^{1/2}$]")
    ax.set_ylabel(r"$D_H$ [$d\,(gd)^{1/2}$]")
    ax.set_title(r"(b) $D_H$ against $D_L$ in the mixed bins")
    return _save(fig, path)


def plot_segregation_check(check: xr.Dataset, cases, path, vary="theta_deg", figure="13") -> str:
    """Figs 13/14: [f(1−f)]⁻¹ df/dy against 1/T_E; theory lines solid, fitted slopes dashed."""
    fig, ax = plt.subplots(figsize=(5.6, 4.4))
    x_top = 0.0
    for ds, colour in zip(cases, _colours(len(cases))):
        name = str(ds.attrs["case"])
        row = check.sel(case=name)
        x, xe = row["inverse_effective_temperature"].values, row["inverse_effective_temperature_stderr"].values
        g, ge = row["segregation_gradient"].values, row["segregation_gradient_stderr"].values
        used = row["used"].fillna(0).values == 1
        style = _style(ds, colour)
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
            ax.plot(xs, fitted * xs, color=style["color"], lw=1, ls="--",
                    label=f"fitted slope {_pm(fitted, fitted_err, 3)}")
    if x_top == 0.0:
        ax.text(0.5, 0.9, f"no bulk bin with {check.attrs['heavy_fraction_limit']:g} < f < "
                f"{1 - check.attrs['heavy_fraction_limit']:g}", transform=ax.transAxes, ha="center", color="0.3")
    ax.axhline(0, color="k", lw=0.4)
    ax.set_xlabel(r"$1/T_E$ [$(m_L g d)^{-1}$]")
    ax.set_ylabel(r"$[f(1-f)]^{-1}\,df/dy$ [$d^{-1}$]")
    ax.legend(fontsize=6)
    ax.set_title(f"Segregation check, eq. 3.29 (analogue of fig {figure}); open: bins not fitted")
    return _save(fig, path)


# ----------------------------------------------------------------------------- figs 15-17
def plot_prediction(cases, predictions, comparisons, path, vary="theta_deg", figure="15") -> str:
    """Figs 15–17: I, φ, f, τ_xy, γ̇, v_x of the DEM (symbols) and the predictor (lines)."""
    names = ["inertial_number", "packing_fraction", "heavy_fraction", "shear_stress", "shear_rate", "velocity_x"]
    fig, axes = _panels(len(names))
    for ds, colour in zip(cases, _colours(len(cases))):
        name = str(ds.attrs["case"])
        pred, comp = predictions.get(name), comparisons.get(name)
        style = _style(ds, colour)
        label = case_label(ds, vary)
        for ax, var in zip(axes, names):
            if comp is not None:
                keep = _below_surface(comp)
                y = comp["y"].values[keep]
                ax.errorbar(comp[f"dem_{var}"].values[keep], y, xerr=comp[f"dem_{var}_stderr"].values[keep],
                            fmt="o", ms=3.2, color=style["color"], mfc=style["color"] if is_steady(ds) else "white",
                            elinewidth=0.6, capsize=1, linestyle="none", label=f"DEM {label}")
            if pred is not None:
                ax.plot(pred[var].values, pred["y"].values, color=style["color"], lw=1.2,
                        ls=style["linestyle"], label=f"model {label}")
    for ax, var, tag in zip(axes, names, "abcdef"):
        ax.set_xlabel(LABEL[var])
        ax.set_title(f"({tag})")
    axes[0].set_ylabel(LABEL["y"])
    axes[2].legend(fontsize=6, loc="best")
    first = next(iter(comparisons.values()), None)
    coeff = (f"b = {first.attrs['b']:.4g}, c = {first.attrs['c']:.3g} ({first.attrs.get('drag_coefficient_model', '')})"
             if first is not None else "")
    fig.suptitle(f"Predictor (lines) against DEM (symbols), analogue of fig {figure}; {coeff}", fontsize=8)
    return _save(fig, path)


def plot_transient(rows, path) -> str:
    """The approach to the segregated state: Δy(t) of every equilibration history of the
    mixtures (symbols) and of the time-dependent model from the same first segment (lines),
    with the relaxation times τ of both (:mod:`analysis.transient`)."""
    fig, ax = plt.subplots(figsize=(7.5, 4.5))
    for row, colour in zip(rows, _colours(len(rows))):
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
    return _save(fig, path)


# ----------------------------------------------------------------------------- error vs run time
def _reference_line(ax, x, y, label=r"$\propto t^{-1/2}$"):
    x, y = np.asarray(x, float), np.asarray(y, float)
    ok = np.isfinite(x) & np.isfinite(y) & (x > 0) & (y > 0)
    if not ok.any():
        return
    x0, y0 = x[ok][0], y[ok][0]
    xs = np.geomspace(x[ok].min(), x[ok].max() * 1.5, 10)
    ax.plot(xs, y0 * np.sqrt(x0 / xs), "k:", lw=0.9, label=label)


def plot_field_errors(convergence: xr.Dataset, path) -> str:
    """Bulk-median standard errors of the main fields against simulated production time."""
    fields = list(MAIN_FIELDS)
    fig, axes = plt.subplots(3, 3, figsize=(11, 9))
    cases = convergence["case"].values
    colours = _colours(len(cases))
    for ax, field in zip(axes.ravel(), fields):
        drawn = False
        all_t, all_e = [], []
        for i, (case, colour) in enumerate(zip(cases, colours)):
            t = convergence["simulated_time"].values[i]
            e = convergence["field_error"].sel(field=field).values[i]
            ok = np.isfinite(t) & np.isfinite(e) & (e > 0)
            if ok.any():
                ax.plot(t[ok], e[ok], "o-", ms=3, lw=0.8, color=colour, label=str(case))
                drawn = True
                all_t.append(t[ok])
                all_e.append(e[ok])
        if drawn:
            t0 = np.concatenate(all_t)
            e0 = np.concatenate(all_e)
            order = np.argsort(t0)
            _reference_line(ax, t0[order], np.full_like(t0, np.median(e0[t0 == t0.min()]))[order])
            _loglog(ax)
            kind = str(convergence["field_error_kind"].sel(field=field).values)
            ax.set_ylabel(("relative " if kind == "relative" else "absolute ") + "std. error")
        else:
            _no_data(ax, f"{field}: no case with two or more blocks")
        ax.set_title(field.replace("_", " "))
        ax.set_xlabel(r"simulated production time [$(d/g)^{1/2}$]")
    handles, labels = axes.ravel()[0].get_legend_handles_labels()
    if handles:
        fig.legend(handles, labels, loc="lower center", ncol=min(len(labels), 5), fontsize=7)
    note = convergence.attrs.get("cases_without_block_means", "")
    fig.suptitle("Bulk-median standard error of the fields against run time (first k blocks)"
                 + (f"\nno block means stored: {note}" if note else ""), fontsize=9)
    fig.tight_layout(rect=(0, 0.05, 1, 0.96))
    return _save(fig, path)


def plot_fit_errors(convergence: xr.Dataset, path) -> str:
    """Relative errors of b and c against wall seconds (with the t^-½ extrapolation to the
    target) and the predictor-vs-DEM RMS of f against simulated time."""
    fig, axes = _panels(3, cols=2, width=4.6, height=3.6, sharey=False, ylabel=None)
    target = convergence.attrs["target_relative_error"]
    for ax, name, title in ((axes[0], "b", "b (D = b γ̇)"), (axes[1], "c", "pooled c")):
        value = convergence["b" if name == "b" else "c_pooled"].values
        err = convergence["b_stderr" if name == "b" else "c_pooled_stderr"].values
        wall = convergence[f"{name}_wall_seconds"].values
        with np.errstate(invalid="ignore", divide="ignore"):
            rel = np.abs(err / value)
        ok = np.isfinite(rel) & np.isfinite(wall) & (wall > 0) & (rel > 0)
        if not ok.any():
            _no_data(ax, f"{title}: no error estimate\n(needs two blocks or runs and a fit)")
            ax.set_title(title)
            continue
        ax.plot(wall[ok], rel[ok], "o-", color="C0", label="measured (first k blocks)")
        amp = convergence.attrs[f"{name}_error_amplitude_wall"]
        w_target = convergence.attrs[f"{name}_production_wall_seconds_to_target"]
        if np.isfinite(amp):
            xs = np.geomspace(min(w_target, wall[ok].min()) / 1.5, max(w_target, wall[ok].max()) * 1.5, 30)
            ax.plot(xs, amp / np.sqrt(xs), "k:", label=r"$A\,W^{-1/2}$ fit")
            ax.axhline(target, color="C3", lw=0.8, label=f"target {100 * target:g} %")
            ax.axvline(w_target, color="C3", lw=0.8, ls="--",
                       label=f"production wall {w_target:.3g} s\n(+ {convergence.attrs[f'{name}_overhead_wall_seconds']:.3g} s overhead)")
        _loglog(ax)
        ax.set_xlabel("production wall seconds (cases of the fit, summed)")
        ax.set_ylabel(f"relative standard error of {name}")
        ax.set_title(title)
        ax.legend(fontsize=6)
    ax = axes[2]
    drawn = False
    mix = convergence["study"].values == "mixture"
    for i in np.flatnonzero(mix):
        t = convergence["simulated_time"].values[i]
        r = convergence["heavy_fraction_rms_difference"].values[i]
        ok = np.isfinite(t) & np.isfinite(r)
        if ok.any():
            ax.plot(t[ok], r[ok], "o-", ms=3, label=str(convergence["case"].values[i]))
            drawn = True
    if drawn:
        _loglog(ax)
        ax.set_xlabel(r"simulated production time [$(d/g)^{1/2}$]")
        ax.set_ylabel(r"RMS$_{bulk}(f_{DEM} - f_{model})$")
        ax.legend(fontsize=6)
    else:
        _no_data(ax, "no mixture comparison")
    ax.set_title("predictor against DEM, f")
    fig.suptitle(f"Error of the fitted coefficients against run time, scene {convergence.attrs['scene']}")
    return _save(fig, path)


def plot_scene_comparison(convergences, path) -> str:
    """σ_b/b and σ_c/c against total wall seconds (production + overhead) for every scene."""
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.3))
    for ax, name in zip(axes, ("b", "c")):
        drawn = False
        for k, conv in enumerate(convergences):
            value = conv["b" if name == "b" else "c_pooled"].values
            err = conv["b_stderr" if name == "b" else "c_pooled_stderr"].values
            wall = conv[f"{name}_wall_seconds"].values + conv.attrs[f"{name}_overhead_wall_seconds"]
            with np.errstate(invalid="ignore", divide="ignore"):
                rel = np.abs(err / value)
            ok = np.isfinite(rel) & np.isfinite(wall) & (wall > 0) & (rel > 0)
            if ok.any():
                colour = f"C{k}"
                ax.plot(wall[ok], rel[ok], "o-", color=colour, label=f"scene {conv.attrs['scene']}")
                drawn = True
                amp = conv.attrs[f"{name}_error_amplitude_wall"]
                overhead = conv.attrs[f"{name}_overhead_wall_seconds"]
                needed = conv.attrs[f"{name}_production_wall_seconds_to_target"]
                if np.isfinite(amp) and np.isfinite(needed):
                    production = np.geomspace(max(min(needed, wall[ok].min() - overhead), 1e-3),
                                              max(needed, wall[ok].max() - overhead) * 1.5, 40)
                    ax.plot(production + overhead, amp / np.sqrt(production), ":", color=colour,
                            label=f"{conv.attrs['scene']}: to target {needed + overhead:.3g} s")
        if drawn:
            _loglog(ax)
            target = convergences[0].attrs["target_relative_error"]
            ax.axhline(target, color="C3", lw=0.8, label=f"target {100 * target:g} %")
            ax.legend(fontsize=7)
            ax.set_xlabel("wall seconds of the cases, summed\n(spin-up + equilibration + production)")
            ax.set_ylabel(f"relative standard error of {name}")
        else:
            _no_data(ax, f"{name}: no scene with an error estimate")
        ax.set_title(f"{name}: scenes compared (dotted: $A\\,W_{{prod}}^{{-1/2}}$ + overhead)")
    return _save(fig, path)


# ----------------------------------------------------------------------------- HTML
def html_page(title: str, body: str) -> str:
    style = ("body{font-family:sans-serif;font-size:13px;margin:1em}"
             "table{border-collapse:collapse;margin:0.5em 0}"
             "td,th{border:1px solid #bbb;padding:3px 7px;text-align:left;vertical-align:top}"
             "th{background:#eee}.agree{background:#d9f2d9}.disagree{background:#f8d0d0}"
             ".insufficient{background:#f3f3c8}.inconclusive{background:#f3e3c8}")
    return (f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>{title}</title>"
            f"<style>{style}</style></head><body><h2>{title}</h2>{body}</body></html>\n")
