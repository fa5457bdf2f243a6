"""Snakemake adapter: each mixture's final configuration, drawn (side view) and written for
OVITO (extended XYZ, one frame per start; analysis.fields.snapshot)."""
import logging
import sys

from analysis.fields.finished_cases import open_cases
from analysis.fields.snapshot import write_layer_files
from analysis.report.figures.layers import draw_layers

sys.stderr = open(snakemake.log[0], "w")  # `snakemake` is injected by Snakemake
logging.basicConfig(stream=sys.stderr, level=logging.INFO)
cases = {ds.attrs["case"]: ds for ds in open_cases(snakemake.input.fields)}
for name, state in write_layer_files(cases, snakemake.output.layers).items():
    logging.info("%s: %s", name, state)
draw_layers(cases, snakemake.output.figure)
