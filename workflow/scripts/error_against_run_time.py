"""Snakemake adapter: statistical errors of fields, b, c and f(y) against run time."""
import logging
import sys

from analysis.core.netcdf import write_netcdf_atomic
from analysis.fields.finished_cases import AnalysisSettings, open_cases, open_fields
from analysis.fits.error_against_run_time import error_against_run_time_dataset

sys.stderr = open(snakemake.log[0], "w")  # `snakemake` is injected by Snakemake
logging.basicConfig(stream=sys.stderr, level=logging.INFO)
inp, p = snakemake.input, snakemake.params
tracer_cases = list(zip(open_cases(inp.tracers), open_cases(inp.tracer_fields),
                        open_cases(inp.tracer_base_fields)))
settings = AnalysisSettings.restricted(p.analysis)
out = error_against_run_time_dataset(open_fields(inp.fields, settings), tracer_cases, open_cases(inp.comparisons),
                          settings, p.scene)
for name in ("b", "c"):
    logging.info("%s: final relative error %s; wall seconds to %.0f %%: %s", name,
                 out.attrs[f"{name}_relative_error_final"], 100 * out.attrs["target_relative_error"],
                 out.attrs[f"{name}_wall_seconds_to_target"])
if out.attrs["cases_without_block_means"]:
    logging.warning("no block means stored (left out): %s", out.attrs["cases_without_block_means"])
write_netcdf_atomic(out, snakemake.output.error_against_run_time)
