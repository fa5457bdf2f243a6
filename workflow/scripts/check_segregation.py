"""Snakemake adapter: segregation check [f(1-f)]^-1 df/dy against 1/T_E (figs 13-14)."""
import logging
import sys

import xarray as xr

from analysis.core.netcdf import write_netcdf_atomic
from analysis.fields.finished_cases import AnalysisSettings
from analysis.fits.segregation_check import segregation_check_dataset

sys.stderr = open(snakemake.log[0], "w")  # `snakemake` is injected by Snakemake
logging.basicConfig(stream=sys.stderr, level=logging.INFO)
temperatures = xr.load_dataset(snakemake.input.temperature)
out = segregation_check_dataset(temperatures, AnalysisSettings.restricted(snakemake.params.analysis))
for case in out["case"].values:
    row = out.sel(case=case)
    logging.info("%s: slope %.4g +- %.2g, theory %.4g (%d bins)", case, row["fitted_slope"],
                 row["fitted_slope_stderr"], row["theory_slope"], row["n_points"])
write_netcdf_atomic(out, snakemake.output.check)
