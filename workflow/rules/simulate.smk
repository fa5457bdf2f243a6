# DEM cases (§2) through LAMMPS' Python module: one rule per study, each running
# `python -m analysis.dem.cli` (src/analysis/dem/cli.py).
#
# A job's only physics parameter is its case configuration (analysis.campaign.config.case_config):
# exactly what its trajectory depends on, so that editing another case, the analysis, the
# description or the stability study reruns no finished case.  The interpreter, the MPI
# launcher and the checkpoint and progress intervals are RunOnly parameters (not recorded
# by Snakemake: changing them reruns nothing).
#
# MPI_RANKS, DEM_COMMAND, dem_params, dem_threads and dem_resources are in common.smk.
#
# MPI: a scene's `mpi_ranks` (default 1) ranks per case, requested through the resources
# `tasks` (the ranks) and `mpi` (the launcher, by default mpiexec of the mpich wheel next to
# this Python; e.g. "srun --mpi=pmi2" on a SLURM cluster).  One rank runs without a
# launcher (and without an `mpi` resource, which the SLURM executor refuses for one task).
# Per rule: --set-resources simulate_mixture:tasks=4 simulate_mixture:mpi=mpiexec
# --set-threads simulate_mixture=4.

rule simulate_base:
    input:
        base=base_packing_file(),
    output:
        fields=f"{RESULTS}/base/{{case}}/fields.nc",
        restart=f"{RESULTS}/base/{{case}}/steady.restart",
    log:
        f"{RESULTS}/logs/base/{{case}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/base/{{case}}.tsv"
    params:
        **dem_params("base"),
    threads: dem_threads("base")
    conda:
        "../envs/campaign.yaml"
    resources:
        mem_mb=2000,
        runtime=24 * 60,
        **dem_resources("base"),
    shell:
        f"{DEM_COMMAND} --restart-out {{output.restart:q}} > {{log:q}} 2>&1"


# a published mixture of the scene's adopt_from folder is a finished output: copied, not rerun
# (analysis.campaign.adopt); the rule matches only those cases ("(?!)" matches none)
ruleorder: adopt_mixture > simulate_mixture


rule adopt_mixture:
    input:
        published=lambda w: workflow_path(ADOPTED["mixture"][w.case][0]),
    output:
        fields=f"{RESULTS}/mixture/{{case}}/fields.nc",
    wildcard_constraints:
        case="|".join(re.escape(c) for c in ADOPTED_MIXTURES) or "(?!)",
    log:
        f"{RESULTS}/logs/mixture/{{case}}.adopted.log",
    conda:
        "../envs/campaign.yaml"
    shell:
        "cp {input.published:q} {output.fields:q} && echo 'adopted from {input.published}' > {log:q}"


rule simulate_mixture:
    input:
        base=base_packing_file(),
        starts=mixture_start_files,
    output:
        fields=f"{RESULTS}/mixture/{{case}}/fields.nc",
    log:
        f"{RESULTS}/logs/mixture/{{case}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/mixture/{{case}}.tsv"
    params:
        **dem_params("mixture"),
    threads: dem_threads("mixture")
    conda:
        "../envs/campaign.yaml"
    resources:
        mem_mb=2000,
        runtime=72 * 60,
        **dem_resources("mixture"),
    shell:
        f"{DEM_COMMAND} > {{log:q}} 2>&1"


rule simulate_tracer:
    input:
        base=base_packing_file(),
        restart=lambda w: f"{RESULTS}/base/{tracer_base_case(w)}/steady.restart",
        base_fields=lambda w: f"{RESULTS}/base/{tracer_base_case(w)}/fields.nc",
    output:
        fields=f"{RESULTS}/tracer/{{case}}/fields.nc",
        tracers=f"{RESULTS}/tracer/{{case}}/tracers.nc",
    log:
        f"{RESULTS}/logs/tracer/{{case}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/tracer/{{case}}.tsv"
    params:
        **dem_params("tracer"),
    threads: dem_threads("tracer")
    conda:
        "../envs/campaign.yaml"
    resources:
        mem_mb=2000,
        runtime=12 * 60,
        **dem_resources("tracer"),
    shell:
        f"{DEM_COMMAND} --restart-in {{input.restart:q}} --base-fields {{input.base_fields:q}}"
        " --tracers-out {output.tracers:q} > {log:q} 2>&1"
