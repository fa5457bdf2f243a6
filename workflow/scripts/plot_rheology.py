"""Snakemake adapter: mu(I) and phi(I) of the base flows against table 2."""
import json
import sys

from analysis.report.figures.rheology import plot_rheology

sys.stderr = open(snakemake.log[0], "w")  # `snakemake` is injected by Snakemake
plot_rheology(json.loads(open(snakemake.input.fit).read()), snakemake.output.figure)
