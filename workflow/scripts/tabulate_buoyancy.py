"""Snakemake adapter: buoyancy F_b/cos(theta) of the base cases (tables 3-4)."""
import logging
import sys

from analysis.core.netcdf import write_netcdf_atomic
from analysis.fields.finished_cases import AnalysisSettings, open_cases
from analysis.fits.buoyancy import buoyancy_dataset

sys.stderr = open(snakemake.log[0], "w")  # `snakemake` is injected by Snakemake
logging.basicConfig(stream=sys.stderr, level=logging.INFO)
settings = AnalysisSettings.restricted(snakemake.params.analysis)
table = buoyancy_dataset(open_cases(snakemake.input.fields), settings)
logging.info("%s", table[["theta_deg", "friction", "buoyancy_total_over_cos_theta"]].to_dataframe())
write_netcdf_atomic(table, snakemake.output.buoyancy)
