"""Snakemake adapter: statistical errors of fields, b, c and f(y) against run time."""
import logging
import sys

from analysis.finished_cases import AnalysisSettings, open_cases, open_fields
from analysis.convergence import convergence_dataset
from analysis.netcdf import write_netcdf_atomic

sys.stderr = open(snakemake.log[0], "w")  # noqa: F821 - injected by Snakemake
logging.basicConfig(stream=sys.stderr, level=logging.INFO)
inp, p = snakemake.input, snakemake.params  # noqa: F821
tracer_cases = list(zip(open_cases(inp.tracers), open_cases(inp.tracer_fields),
                        open_cases(inp.tracer_base_fields)))
settings = AnalysisSettings(**p.analysis)
out = convergence_dataset(open_fields(inp.fields, settings), tracer_cases, open_cases(inp.comparisons),
                          settings, p.scene)
for name in ("b", "c"):
    logging.info("%s: final relative error %s; wall seconds to %.0f %%: %s", name,
                 out.attrs[f"{name}_relative_error_final"], 100 * out.attrs["target_relative_error"],
                 out.attrs[f"{name}_wall_seconds_to_target"])
if out.attrs["cases_without_block_means"]:
    logging.warning("no block means stored (left out): %s", out.attrs["cases_without_block_means"])
write_netcdf_atomic(out, snakemake.output.convergence)  # noqa: F821
