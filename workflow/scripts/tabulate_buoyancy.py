"""Snakemake adapter: buoyancy F_b/cos(theta) of the base cases (tables 3-4)."""
import logging
import sys

from analysis.buoyancy import buoyancy_dataset
from analysis.finished_cases import AnalysisSettings, open_cases
from analysis.netcdf import write_netcdf_atomic

sys.stderr = open(snakemake.log[0], "w")  # noqa: F821 - injected by Snakemake
logging.basicConfig(stream=sys.stderr, level=logging.INFO)
settings = AnalysisSettings(**snakemake.params.analysis)  # noqa: F821
table = buoyancy_dataset(open_cases(snakemake.input.fields), settings)  # noqa: F821
logging.info("%s", table[["theta_deg", "friction", "buoyancy_total_over_cos_theta"]].to_dataframe())
write_netcdf_atomic(table, snakemake.output.buoyancy)  # noqa: F821
