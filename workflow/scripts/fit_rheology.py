"""Snakemake adapter: the rheology fit (mu(I), phi(I), a) of the base flows."""
import sys

from analysis.fits.rheology import fit_rheology_files

sys.stderr = open(snakemake.log[0], "w")  # `snakemake` is injected by Snakemake
inp, out, p = snakemake.input, snakemake.output, snakemake.params
fit_rheology_files(inp.fields, out.fit, exclusion=p.analysis["bulk_exclusion"],
                   surface_ratio=p.analysis["surface_ratio"], check_files=inp.checks,
                   theta_max=p.analysis["rheology_theta_max"])
