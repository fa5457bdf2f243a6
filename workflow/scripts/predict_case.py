"""Snakemake adapter: continuum prediction (§3.3, §4.3) for one DEM mixture case with the
fitted b and c(phi), and its comparison with the DEM fields."""
import logging
import sys

import xarray as xr

from analysis.finished_cases import AnalysisSettings
from analysis.coefficients import read_coefficients
from analysis.comparison import compare, predict_for_case
from analysis.drag import DragCoefficientModel
from analysis.netcdf import write_netcdf_atomic

sys.stderr = open(snakemake.log[0], "w")  # noqa: F821 - injected by Snakemake
logging.basicConfig(stream=sys.stderr, level=logging.INFO)
inp, out, p = snakemake.input, snakemake.output, snakemake.params  # noqa: F821
coefficients = read_coefficients(inp.coefficients)
drag_model = DragCoefficientModel(coefficients)
dem = xr.load_dataset(inp.fields)
prediction = predict_for_case(dem, coefficients["b_used"], drag_model)
prediction.attrs["b_source"] = coefficients["b_source"]
comparison = compare(dem, prediction, AnalysisSettings(**p.analysis))
comparison.attrs["b_source"] = coefficients["b_source"]
logging.info("prediction for %s: H = %.3f d, b = %.4g (%s), c = %.4g (%s)", dem.attrs["case"],
             prediction.attrs["height"], prediction.attrs["b"], coefficients["b_source"],
             prediction.attrs["c"], drag_model.description)
for name, rms, worst in zip(comparison["variable"].values, comparison["rms_difference"].values,
                            comparison["max_abs_difference"].values):
    logging.info("  %-17s RMS %.4g  max %.4g", name, rms, worst)
write_netcdf_atomic(prediction, out.prediction)
write_netcdf_atomic(comparison, out.comparison)
