"""Snakemake adapter: continuum prediction (§3.3, §4.3) for one DEM mixture case with the
fitted b and c(phi) (c at the case's bulk phi), its band from the jackknife replicates of b
and c, and its comparison with the DEM fields; the calibrated rule adds the fitted rheology
and the boundary layers of a base flow at the case's theta."""
import logging
import sys

import xarray as xr

from analysis.campaign.config import repository_relative
from analysis.comparison.steady import compare, predict_with_band
from analysis.continuum import BoundaryLayerError, read_rheology_file
from analysis.core.netcdf import write_netcdf_atomic
from analysis.fields.boundary_layers import measure_boundary_layers
from analysis.fields.finished_cases import AnalysisSettings, open_fields
from analysis.fields.steady_errors import with_flow_errors_from
from analysis.fits.coefficients import read_coefficients
from analysis.fits.drag import DragCoefficientModel, drag_model_replicates

sys.stderr = open(snakemake.log[0], "w")  # `snakemake` is injected by Snakemake
logging.basicConfig(stream=sys.stderr, level=logging.INFO)
inp, out, p = snakemake.input, snakemake.output, snakemake.params
coefficients = read_coefficients(inp.coefficients)
drag_model = DragCoefficientModel(coefficients)
settings = AnalysisSettings.restricted(p.analysis)
dem, = open_fields([inp.fields], settings)
if inp.get("flow_series"):  # fields without series of their own: another run's (flow_series_from)
    dem = with_flow_errors_from(dem, xr.load_dataset(inp.flow_series))
fit_file = inp.get("rheology") or None  # the calibrated rule's fit file; else table 2
rheology = read_rheology_file(fit_file) if fit_file else None  # read once, not per replicate
boundary_flow = inp.get("boundary_flow") or None  # the calibrated rule's base flow at the case's θ
layers, no_layers = None, "no base flow at the case's theta"
if boundary_flow:
    try:
        layers = measure_boundary_layers(xr.load_dataset(boundary_flow), settings.bulk_exclusion,
                                         settings.surface_ratio)
    except BoundaryLayerError as error:  # a flow too thin or short to show its layers
        no_layers = f"{repository_relative(boundary_flow)} unusable: {error}"
        logging.warning("no boundary layers: %s", no_layers)
prediction = predict_with_band(dem, coefficients["b_used"], drag_model, settings,
                               b_replicates=coefficients.get("b_used_replicates") or [],
                               drag_replicates=drag_model_replicates(coefficients),
                               rheology=rheology, boundary_layers=layers)
source = f"fit file {repository_relative(fit_file)}" if fit_file else "table 2 of the paper"
if fit_file:
    source += (f"; boundary layers of {repository_relative(boundary_flow)}" if layers is not None
               else f"; no boundary layers ({no_layers})")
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
