# Density difference-driven segregation in a dense granular flow (Tripathi & Khakhar 2013):
# a LAMMPS campaign swept from config.yaml.  This file is the table of contents.
#
#   snakemake --cores 2                          # the default scene (quick)
#   snakemake --cores 2 --config scene=medium    # another scene of config.yaml
#   snakemake --config scene=medium --report results/medium/report.html   # figure report

from snakemake.utils import min_version

min_version("9.0")


configfile: "config.yaml"


report: "workflow/report/workflow.rst"


include: "workflow/rules/common.smk"
include: "workflow/rules/analysis_inputs.smk"
include: "workflow/rules/base_packing.smk"
include: "workflow/rules/simulate.smk"
include: "workflow/rules/stability.smk"
include: "workflow/rules/fits.smk"
include: "workflow/rules/continuum.smk"
include: "workflow/rules/report.smk"


rule all:
    input:
        all_targets(),
    default_target: True


onstart:
    # the cost of the pending DEM jobs, before they start (real runs only: not -n or --lint)
    print_estimate(workflow)
