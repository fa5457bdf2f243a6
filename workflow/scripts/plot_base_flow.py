"""Snakemake adapter: fig 3 (base-flow profiles) and tables 3-4 (buoyancy)."""
import sys
from pathlib import Path

import xarray as xr

from analysis.cases import open_cases
from analysis.figures import buoyancy_tables_html, plot_base_flow, plot_buoyancy

sys.stderr = open(snakemake.log[0], "w")  # noqa: F821 - injected by Snakemake
inp, out = snakemake.input, snakemake.output  # noqa: F821
plot_base_flow(open_cases(inp.fields), out.profiles)
buoyancy = xr.load_dataset(inp.buoyancy)
plot_buoyancy(buoyancy, out.buoyancy)
Path(out.tables).write_text(buoyancy_tables_html(buoyancy))
