"""Snakemake adapter: effective temperature T_E = c pi eta D and T_K of the mixtures (figs 9, 11)."""
import logging
import sys

from analysis.core.netcdf import write_netcdf_atomic
from analysis.fields.finished_cases import AnalysisSettings, open_fields
from analysis.fits.coefficients import read_coefficients
from analysis.fits.drag import DragCoefficientModel, drag_model_replicates
from analysis.fits.effective_temperature import temperature_dataset

sys.stderr = open(snakemake.log[0], "w")  # `snakemake` is injected by Snakemake
logging.basicConfig(stream=sys.stderr, level=logging.INFO)
inp = snakemake.input
coefficients = read_coefficients(inp.coefficients)
model = DragCoefficientModel(coefficients)
settings = AnalysisSettings.restricted(snakemake.params.analysis)
out = temperature_dataset(open_fields(inp.fields, settings), model, settings,
                          drag_model_replicates(coefficients))
logging.info("c: %s; bulk T_E/T_K median %.3g (%.3g - %.3g)", model.description,
             out.attrs["bulk_temperature_ratio_median"], out.attrs["bulk_temperature_ratio_min"],
             out.attrs["bulk_temperature_ratio_max"])
write_netcdf_atomic(out, snakemake.output.temperature)
