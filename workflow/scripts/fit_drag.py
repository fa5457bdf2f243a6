"""Snakemake adapter: fit the Stokes drag coefficient c per inclination and c(phi) (§4.1)."""
import logging
import sys

from analysis.finished_cases import AnalysisSettings, open_cases
from analysis.drag import drag_fit_dataset
from analysis.netcdf import write_netcdf_atomic

sys.stderr = open(snakemake.log[0], "w")  # noqa: F821 - injected by Snakemake
logging.basicConfig(stream=sys.stderr, level=logging.INFO)
inp = snakemake.input  # noqa: F821
settings = AnalysisSettings(**snakemake.params.analysis)  # noqa: F821
pairs = list(zip(open_cases(inp.tracers), open_cases(inp.base_fields)))
fit = drag_fit_dataset(pairs, settings)
for theta, c, err in zip(fit["inclination"].values, fit["c"].values, fit["c_stderr"].values):
    logging.info("theta %g: c = %.4g +- %.2g", theta, c, err)
for case, reason in zip(fit["tracer_case"].values, fit["reason"].values):
    logging.info("%s: %s", case, reason)
for theta, note in zip(fit["inclination"].values, fit["note"].values):
    if str(note):
        logging.warning("theta %g: %s", theta, note)
write_netcdf_atomic(fit, snakemake.output.fit)  # noqa: F821
