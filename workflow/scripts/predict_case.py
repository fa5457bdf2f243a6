"""Snakemake adapter: continuum prediction (§3.3, §4.3) for one DEM mixture case with the
fitted b and c(phi) (c at the case's bulk phi), its band from the jackknife replicates of b
and c, and its comparison with the DEM fields."""
import logging
import sys

from analysis.campaign.config import repository_relative
from analysis.comparison.steady import compare, predict_with_band
from analysis.continuum import read_rheology_file
from analysis.core.netcdf import write_netcdf_atomic
from analysis.fields.finished_cases import AnalysisSettings, open_fields
from analysis.fits.coefficients import read_coefficients
from analysis.fits.drag import DragCoefficientModel, drag_model_replicates

sys.stderr = open(snakemake.log[0], "w")  # `snakemake` is injected by Snakemake
logging.basicConfig(stream=sys.stderr, level=logging.INFO)
inp, out, p = snakemake.input, snakemake.output, snakemake.params
coefficients = read_coefficients(inp.coefficients)
drag_model = DragCoefficientModel(coefficients)
settings = AnalysisSettings.restricted(p.analysis)
dem, = open_fields([inp.fields], settings)
fit_file = inp.get("rheology") or None  # the calibrated rule's fit file; else table 2
rheology = read_rheology_file(fit_file) if fit_file else None  # read once, not per replicate
prediction = predict_with_band(dem, coefficients["b_used"], drag_model, settings,
                               b_replicates=coefficients.get("b_used_replicates") or [],
                               drag_replicates=drag_model_replicates(coefficients),
                               rheology=rheology)
source = f"fit file {repository_relative(fit_file)}" if fit_file else "table 2 of the paper"
prediction.attrs.update(b_source=coefficients["b_source"], rheology_source=source)
comparison = compare(dem, prediction, settings)
comparison.attrs.update(b_source=coefficients["b_source"], rheology_source=source)
logging.info("prediction for %s (rheology: %s): H = %.3f d, b = %.4g (%s), c = %.4g (%s)",
             dem.attrs["case"], source,
             prediction.attrs["height"], prediction.attrs["b"], coefficients["b_source"],
             prediction.attrs["c"], drag_model.description)
logging.info("  %s; %s", prediction.attrs["drag_coefficient_packing_note"], prediction.attrs["band_note"])
logging.info("  %s", comparison.attrs["velocity_offset_note"])
for name, rms, worst in zip(comparison["variable"].values, comparison["rms_difference"].values,
                            comparison["max_abs_difference"].values):
    logging.info("  %-17s RMS %.4g  max %.4g", name, rms, worst)
write_netcdf_atomic(prediction, out.prediction)
write_netcdf_atomic(comparison, out.comparison)
