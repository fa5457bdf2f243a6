"""Snakemake adapter: figs 4-5 (tracer drag, c against phi)."""
import sys

import xarray as xr

from analysis.fits.coefficients import read_coefficients
from analysis.report.figures.drag import plot_drag, plot_drag_coefficient

sys.stderr = open(snakemake.log[0], "w")  # `snakemake` is injected by Snakemake
inp, out = snakemake.input, snakemake.output
drag = xr.load_dataset(inp.drag)
plot_drag(drag, out.drag)
plot_drag_coefficient(drag, read_coefficients(inp.coefficients), out.coefficient)
