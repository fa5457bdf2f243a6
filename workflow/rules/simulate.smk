# DEM cases (§2) through LAMMPS' Python module: one rule per study, each running
# `python -m analysis.dem.cli` (src/analysis/dem/cli.py).
#
# MPI: a scene's `mpi_ranks` (default 1) ranks per case, requested through the resources
# `tasks` (the ranks) and `mpi` (the launcher, by default mpiexec of the mpich wheel next to
# this Python; e.g. "srun --mpi=pmi2" on a SLURM cluster).  One rank runs without a
# launcher (and without an `mpi` resource, which the SLURM executor refuses for one task).
# Per rule: --set-resources simulate_mixture:tasks=4 simulate_mixture:mpi=mpiexec
# --set-threads simulate_mixture=4.
import json
import sys

from snakemake_interface_executor_plugins.settings import DeploymentMethod

from analysis.dem.cli import mpi_launcher, mpiexec_beside

_CONDA = DeploymentMethod.CONDA in workflow.deployment_settings.deployment_method
PYTHON = "python" if _CONDA else sys.executable
MPIEXEC = "mpiexec" if _CONDA else mpiexec_beside(sys.executable)
MPI_RANKS = int(SCENE.get("mpi_ranks", 1))
MPI_RESOURCES = {"tasks": MPI_RANKS, **({"mpi": MPIEXEC} if MPI_RANKS > 1 else {})}
SCENE_JSON = json.dumps(SCENE, sort_keys=True)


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
        scene=SCENE_JSON,
        case=lambda w: json.dumps(case_spec("base")(w), sort_keys=True),
        lammps_log=lambda w: f"{RESULTS}/logs/base/{w.case}.lammps.log",
        # not an output: Snakemake keeps it when a job fails, so a rerun resumes from it
        checkpoint_dir=lambda w: f"{RESULTS}/checkpoints/base/{w.case}",
        checkpoint_seconds=SCENE.get("checkpoint_seconds", 300.0),
        python=PYTHON,
        launcher=lambda w, resources: mpi_launcher(resources),
    threads: MPI_RANKS
    conda:
        "../envs/campaign.yaml"
    resources:
        mem_mb=2000,
        runtime=24 * 60,
        cpus_per_task=1,  # per MPI rank (SLURM)
        **MPI_RESOURCES,
    shell:
        "OMP_NUM_THREADS=1 {params.launcher} {params.python} -m analysis.dem.cli --scene {params.scene:q}"
        " --case {params.case:q} --base {input.base:q} --fields {output.fields:q}"
        " --restart-out {output.restart:q}"
        " --lammps-log {params.lammps_log:q} --checkpoint-dir {params.checkpoint_dir:q}"
        " --checkpoint-seconds {params.checkpoint_seconds} > {log:q} 2>&1"


rule simulate_mixture:
    input:
        base=base_packing_file(),
    output:
        fields=f"{RESULTS}/mixture/{{case}}/fields.nc",
    log:
        f"{RESULTS}/logs/mixture/{{case}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/mixture/{{case}}.tsv"
    params:
        scene=SCENE_JSON,
        case=lambda w: json.dumps(case_spec("mixture")(w), sort_keys=True),
        lammps_log=lambda w: f"{RESULTS}/logs/mixture/{w.case}.lammps.log",
        # not an output: Snakemake keeps it when a job fails, so a rerun resumes from it
        checkpoint_dir=lambda w: f"{RESULTS}/checkpoints/mixture/{w.case}",
        checkpoint_seconds=SCENE.get("checkpoint_seconds", 300.0),
        python=PYTHON,
        launcher=lambda w, resources: mpi_launcher(resources),
    threads: MPI_RANKS
    conda:
        "../envs/campaign.yaml"
    resources:
        mem_mb=2000,
        runtime=72 * 60,
        cpus_per_task=1,  # per MPI rank (SLURM)
        **MPI_RESOURCES,
    shell:
        "OMP_NUM_THREADS=1 {params.launcher} {params.python} -m analysis.dem.cli --scene {params.scene:q}"
        " --case {params.case:q} --base {input.base:q} --fields {output.fields:q}"
        " --lammps-log {params.lammps_log:q} --checkpoint-dir {params.checkpoint_dir:q}"
        " --checkpoint-seconds {params.checkpoint_seconds} > {log:q} 2>&1"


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
        scene=SCENE_JSON,
        case=lambda w: json.dumps(case_spec("tracer")(w), sort_keys=True),
        lammps_log=lambda w: f"{RESULTS}/logs/tracer/{w.case}.lammps.log",
        # not an output: Snakemake keeps it when a job fails, so a rerun resumes from it
        checkpoint_dir=lambda w: f"{RESULTS}/checkpoints/tracer/{w.case}",
        checkpoint_seconds=SCENE.get("checkpoint_seconds", 300.0),
        python=PYTHON,
        launcher=lambda w, resources: mpi_launcher(resources),
    threads: MPI_RANKS
    conda:
        "../envs/campaign.yaml"
    resources:
        mem_mb=2000,
        runtime=12 * 60,
        cpus_per_task=1,  # per MPI rank (SLURM)
        **MPI_RESOURCES,
    shell:
        "OMP_NUM_THREADS=1 {params.launcher} {params.python} -m analysis.dem.cli --scene {params.scene:q}"
        " --case {params.case:q} --base {input.base:q} --fields {output.fields:q}"
        " --restart-in {input.restart:q} --base-fields {input.base_fields:q}"
        " --tracers-out {output.tracers:q}"
        " --lammps-log {params.lammps_log:q} --checkpoint-dir {params.checkpoint_dir:q}"
        " --checkpoint-seconds {params.checkpoint_seconds} > {log:q} 2>&1"
