"""Snakemake adapter: error against run time (fields, b, c, f) and the scenes compared."""
import sys

from analysis.fields.finished_cases import open_cases
from analysis.report.figures.error_against_run_time import (
    plot_field_errors,
    plot_fit_errors,
    plot_scene_comparison,
)

sys.stderr = open(snakemake.log[0], "w")  # `snakemake` is injected by Snakemake
inp, out = snakemake.input, snakemake.output
own = open_cases([inp.error_against_run_time])[0]
plot_field_errors(own, out.fields)
plot_fit_errors(own, out.fits)
plot_scene_comparison([own] + open_cases(inp.other_scenes), out.scenes)
