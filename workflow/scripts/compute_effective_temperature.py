"""Snakemake adapter: effective temperature T_E = c pi eta D and T_K of the mixtures (figs 9, 11)."""
import logging
import sys

from analysis.finished_cases import AnalysisSettings, open_fields
from analysis.coefficients import read_coefficients
from analysis.drag import DragCoefficientModel
from analysis.effective_temperature import temperature_dataset
from analysis.netcdf import write_netcdf_atomic

sys.stderr = open(snakemake.log[0], "w")  # noqa: F821 - injected by Snakemake
logging.basicConfig(stream=sys.stderr, level=logging.INFO)
inp = snakemake.input  # noqa: F821
model = DragCoefficientModel(read_coefficients(inp.coefficients))
settings = AnalysisSettings(**snakemake.params.analysis)  # noqa: F821
out = temperature_dataset(open_fields(inp.fields, settings), model, settings)
logging.info("c: %s; bulk T_E/T_K median %.3g (%.3g - %.3g)", model.description,
             out.attrs["bulk_temperature_ratio_median"], out.attrs["bulk_temperature_ratio_min"],
             out.attrs["bulk_temperature_ratio_max"])
write_netcdf_atomic(out, snakemake.output.temperature)  # noqa: F821
