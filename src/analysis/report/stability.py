"""The outputs of the numerical stability study (:mod:`analysis.dem.stability`): its NetCDF
file, the table as CSV and as an HTML page of the report, and its figure (one panel per
criterion of :data:`analysis.dem.stability.CRITERIA` against dt/t_c, one line per k_n)."""

from __future__ import annotations

import numpy as np
import xarray as xr

from analysis.core.files import atomic_path, write_text_atomic
from analysis.core.netcdf import write_netcdf_atomic
from analysis.dem.stability import CRITERIA
from analysis.report.figures.common import FIGURE_DPI, plt
from analysis.report.html import html_page


def write_stability_outputs(ds: xr.Dataset, data_path, table_path, figure_path,
                            html_path) -> None:
    """NetCDF, the CSV table and the same table as an HTML page (for the report), and the
    figure of the study (each written atomically)."""
    write_netcdf_atomic(ds, data_path)
    table = ds.drop_vars([v for v in ds.data_vars if "pair" not in ds[v].dims]).to_dataframe()
    scalars = ds[["energy_drift", "max_energy_deviation", "collisions_per_particle",
                  "chute_max_overlap", "stable"]].to_dataframe()
    table = table.join(scalars, on=["normal_stiffness", "timestep_fraction"])
    with atomic_path(table_path) as tmp:
        table.to_csv(tmp)
    criteria = "; ".join(f"{k} ≤ {v:g}" for k, v in CRITERIA.items())
    page = html_page("Stability of the contact model: every stiffness, time step and pair",
                     f"<p>stable = 1 where every criterion holds ({criteria}); default "
                     f"k_n = {ds.attrs['default_normal_stiffness']:g}, dt/t_c = "
                     f"{ds.attrs['default_timestep_fraction']:g}.</p>"
                     + table.reset_index().to_html(index=False, float_format=lambda v: f"{v:.4g}",
                                                   border=0, table_id="stability-table"))
    write_text_atomic(html_path, page)

    panels = [
        (np.abs(ds["restitution_error"]).max("pair"), "max |e_n - e_target|", "restitution_error"),
        (np.abs(ds["contact_time_ratio"] - 1).max("pair"), "max |t_contact / t_c - 1|", "contact_time_error"),
        (np.abs(ds["max_energy_deviation"]), "elastic gas: max |ΔE / E|", "energy_drift"),
        (ds["chute_max_overlap"], "chute spin-up: max overlap / d", "chute_overlap"),
    ]
    fig, axes = plt.subplots(2, 2, figsize=(10, 8))
    fractions = ds["timestep_fraction"].values
    colours = plt.cm.viridis(np.linspace(0, 0.85, ds.sizes["normal_stiffness"]))
    for ax, (values, label, criterion) in zip(axes.ravel(), panels):
        for colour, kn in zip(colours, ds["normal_stiffness"].values):
            v = np.maximum(values.sel(normal_stiffness=kn).values, 1e-12)
            stable = ds["stable"].sel(normal_stiffness=kn).values.astype(bool)
            ax.plot(fractions, v, "-", color=colour, label=f"k_n = {kn:.0e}")
            ax.plot(fractions[stable], v[stable], "o", color=colour)
            ax.plot(fractions[~stable], v[~stable], "o", mfc="none", color=colour)
            if kn == ds.attrs["default_normal_stiffness"] and \
                    ds.attrs["default_timestep_fraction"] in fractions:
                j = list(fractions).index(ds.attrs["default_timestep_fraction"])
                ax.plot(fractions[j], v[j], "*", ms=16, color="crimson", label="default")
        ax.axhline(CRITERIA[criterion], ls="--", color="grey")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("dt / t_c (light pair)")
        ax.set_ylabel(label)
    axes[0, 0].legend(fontsize=8)
    fig.suptitle("Stability of the contact model (filled: all criteria met; dashed: criterion)")
    fig.tight_layout()
    with atomic_path(figure_path) as tmp:
        fig.savefig(tmp, dpi=FIGURE_DPI)
    plt.close(fig)
