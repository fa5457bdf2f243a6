"""Snakemake adapter: error against run time (fields, b, c, f) and the scenes compared."""
import sys

from analysis.finished_cases import open_cases
from analysis.report.figures.convergence import (
    plot_field_errors,
    plot_fit_errors,
    plot_scene_comparison,
)

sys.stderr = open(snakemake.log[0], "w")  # noqa: F821 - injected by Snakemake
inp, out = snakemake.input, snakemake.output  # noqa: F821
own = open_cases([inp.convergence])[0]
plot_field_errors(own, out.fields)
plot_fit_errors(own, out.fits)
plot_scene_comparison([own] + open_cases(inp.other_scenes), out.scenes)
