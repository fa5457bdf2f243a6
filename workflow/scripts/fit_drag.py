"""Snakemake adapter: fit the Stokes drag coefficient c per inclination and c(phi) (§4.1)."""
import logging
import sys

from analysis.core.netcdf import write_netcdf_atomic
from analysis.fields.finished_cases import AnalysisSettings, open_cases
from analysis.fits.drag import drag_fit_dataset

sys.stderr = open(snakemake.log[0], "w")  # `snakemake` is injected by Snakemake
logging.basicConfig(stream=sys.stderr, level=logging.INFO)
inp = snakemake.input
settings = AnalysisSettings.restricted(snakemake.params.analysis)
cases = list(zip(open_cases(inp.tracers), open_cases(inp.base_fields), open_cases(inp.tracer_fields)))
fit = drag_fit_dataset(cases, settings)
for theta, c, err in zip(fit["inclination"].values, fit["c"].values, fit["c_stderr"].values):
    logging.info("theta %g: c = %.4g +- %.2g", theta, c, err)
for case, reason in zip(fit["tracer_case"].values, fit["reason"].values):
    logging.info("%s: %s", case, reason)
for theta, note in zip(fit["inclination"].values, fit["note"].values):
    if str(note):
        logging.warning("theta %g: %s", theta, note)
write_netcdf_atomic(fit, snakemake.output.fit)
