"""Figures of the error against run time: the bulk-median standard errors of the fields
against simulated time, the relative errors of b and c against wall seconds with their
t^-½ extrapolation to the target, and the scenes compared (:mod:`analysis.fits.error_against_run_time`)."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import xarray as xr

from analysis.fits.error_against_run_time import MAIN_FIELDS
from analysis.report.figures.common import case_colours, loglog, no_data, panels, save_figure


def _reference_line(ax, x, y, label=r"$\propto t^{-1/2}$"):
    """A t^-½ line through the first positive point of (x, y), for the eye."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    ok = np.isfinite(x) & np.isfinite(y) & (x > 0) & (y > 0)
    if not ok.any():
        return
    x0, y0 = x[ok][0], y[ok][0]
    xs = np.geomspace(x[ok].min(), x[ok].max() * 1.5, 10)
    ax.plot(xs, y0 * np.sqrt(x0 / xs), "k:", lw=0.9, label=label)


def plot_field_errors(error_against_run_time: xr.Dataset, path) -> str:
    """Bulk-median standard errors of the main fields against simulated production time."""
    fields = list(MAIN_FIELDS)
    fig, axes = plt.subplots(3, 3, figsize=(11, 9))
    cases = error_against_run_time["case"].values
    colours = case_colours(len(cases))
    for ax, field in zip(axes.ravel(), fields):
        drawn = False
        all_t, all_e = [], []
        for i, (case, colour) in enumerate(zip(cases, colours)):
            t = error_against_run_time["simulated_time"].values[i]
            e = error_against_run_time["field_error"].sel(field=field).values[i]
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
            loglog(ax)
            kind = str(error_against_run_time["field_error_kind"].sel(field=field).values)
            ax.set_ylabel(("relative " if kind == "relative" else "absolute ") + "std. error")
        else:
            no_data(ax, f"{field}: no case with two or more blocks")
        ax.set_title(field.replace("_", " "))
        ax.set_xlabel(r"simulated production time [$(d/g)^{1/2}$]")
    handles, labels = axes.ravel()[0].get_legend_handles_labels()
    if handles:
        fig.legend(handles, labels, loc="lower center", ncol=min(len(labels), 5), fontsize=7)
    note = error_against_run_time.attrs.get("cases_without_block_means", "")
    fig.suptitle("Bulk-median standard error of the fields against run time (first k blocks)"
                 + (f"\nno block means stored: {note}" if note else ""), fontsize=9)
    fig.tight_layout(rect=(0, 0.05, 1, 0.96))
    return save_figure(fig, path)


def plot_fit_errors(error_against_run_time: xr.Dataset, path) -> str:
    """Relative errors of b and c against wall seconds (with the t^-½ extrapolation to the
    target) and the predictor-vs-DEM RMS of f against simulated time."""
    fig, axes = panels(3, cols=2, width=4.6, height=3.6, sharey=False, ylabel=None)
    target = error_against_run_time.attrs["target_relative_error"]
    for ax, name, title in ((axes[0], "b", "b (D = b γ̇)"), (axes[1], "c", "pooled c")):
        value = error_against_run_time["b" if name == "b" else "c_pooled"].values
        err = error_against_run_time["b_stderr" if name == "b" else "c_pooled_stderr"].values
        wall = error_against_run_time[f"{name}_wall_seconds"].values
        with np.errstate(invalid="ignore", divide="ignore"):
            rel = np.abs(err / value)
        ok = np.isfinite(rel) & np.isfinite(wall) & (wall > 0) & (rel > 0)
        if not ok.any():
            no_data(ax, f"{title}: no error estimate\n(needs two blocks or runs and a fit)")
            ax.set_title(title)
            continue
        ax.plot(wall[ok], rel[ok], "o-", color="C0", label="measured (first k blocks)")
        amp = error_against_run_time.attrs[f"{name}_error_amplitude_wall"]
        w_target = error_against_run_time.attrs[f"{name}_production_wall_seconds_to_target"]
        if np.isfinite(amp):
            xs = np.geomspace(min(w_target, wall[ok].min()) / 1.5, max(w_target, wall[ok].max()) * 1.5, 30)
            ax.plot(xs, amp / np.sqrt(xs), "k:", label=r"$A\,W^{-1/2}$ fit")
            ax.axhline(target, color="C3", lw=0.8, label=f"target {100 * target:g} %")
            ax.axvline(w_target, color="C3", lw=0.8, ls="--",
                       label=f"production wall {w_target:.3g} s\n(+ {error_against_run_time.attrs[f'{name}_overhead_wall_seconds']:.3g} s overhead)")
        loglog(ax)
        ax.set_xlabel("production wall seconds (cases of the fit, summed)")
        ax.set_ylabel(f"relative standard error of {name}")
        ax.set_title(title)
        ax.legend(fontsize=6)
    ax = axes[2]
    drawn = False
    mix = error_against_run_time["study"].values == "mixture"
    for i in np.flatnonzero(mix):
        t = error_against_run_time["simulated_time"].values[i]
        r = error_against_run_time["heavy_fraction_rms_difference"].values[i]
        ok = np.isfinite(t) & np.isfinite(r)
        if ok.any():
            ax.plot(t[ok], r[ok], "o-", ms=3, label=str(error_against_run_time["case"].values[i]))
            drawn = True
    if drawn:
        loglog(ax)
        ax.set_xlabel(r"simulated production time [$(d/g)^{1/2}$]")
        ax.set_ylabel(r"RMS$_{bulk}(f_{DEM} - f_{model})$")
        ax.legend(fontsize=6)
    else:
        no_data(ax, "no mixture comparison")
    ax.set_title("predictor against DEM, f")
    fig.suptitle(f"Error of the fitted coefficients against run time, scene {error_against_run_time.attrs['scene']}")
    return save_figure(fig, path)


def plot_scene_comparison(scene_errors, path) -> str:
    """σ_b/b and σ_c/c against total wall seconds (production + overhead) for every scene."""
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.3))
    for ax, name in zip(axes, ("b", "c")):
        drawn = False
        for k, conv in enumerate(scene_errors):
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
            loglog(ax)
            target = scene_errors[0].attrs["target_relative_error"]
            ax.axhline(target, color="C3", lw=0.8, label=f"target {100 * target:g} %")
            ax.legend(fontsize=7)
            ax.set_xlabel("wall seconds of the cases, summed\n(spin-up + equilibration + production)")
            ax.set_ylabel(f"relative standard error of {name}")
        else:
            no_data(ax, f"{name}: no scene with an error estimate")
        ax.set_title(f"{name}: scenes compared (dotted: $A\\,W_{{prod}}^{{-1/2}}$ + overhead)")
    return save_figure(fig, path)
