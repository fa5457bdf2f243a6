"""Snakemake adapter: fig 18 and transient.nc (DEM approach to segregation against eq. 3.21)."""
import logging
import sys

from analysis.comparison.transient import transient_table
from analysis.core.netcdf import write_netcdf_atomic
from analysis.fields.finished_cases import open_cases
from analysis.fits.coefficients import read_coefficients
from analysis.fits.drag import DragCoefficientModel
from analysis.report.figures.prediction import plot_transient

sys.stderr = open(snakemake.log[0], "w")  # `snakemake` is injected by Snakemake
logging.basicConfig(stream=sys.stderr, level=logging.INFO)
inp, out = snakemake.input, snakemake.output
coefficients = read_coefficients(inp.coefficients)
table, rows = transient_table(open_cases(inp.fields), coefficients["b_used"],
                              DragCoefficientModel(coefficients))
for row in rows:
    logging.info("%s %s: tau DEM %.4g, model %.4g, ratio %.3g", row["case"], row["start"],
                 row["dem_relaxation_time"], row["model_relaxation_time"],
                 row["relaxation_time_ratio"])
write_netcdf_atomic(table, out.table)
plot_transient(rows, out.figure)
