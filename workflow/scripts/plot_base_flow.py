"""Snakemake adapter: fig 3 (base-flow profiles) and tables 3-4 (buoyancy)."""
import sys
from pathlib import Path

import xarray as xr

from analysis.fields.finished_cases import open_cases
from analysis.report.figures.base_flow import plot_base_flow, plot_buoyancy
from analysis.report.html import buoyancy_tables_html

sys.stderr = open(snakemake.log[0], "w")  # `snakemake` is injected by Snakemake
inp, out, p = snakemake.input, snakemake.output, snakemake.params
plot_base_flow(open_cases(inp.fields), out.profiles, surface_ratio=p.surface_ratio)
buoyancy = xr.load_dataset(inp.buoyancy)
plot_buoyancy(buoyancy, out.buoyancy)
Path(out.tables).write_text(buoyancy_tables_html(buoyancy))
