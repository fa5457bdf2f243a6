# Configuration checks, case tables and input functions shared by the rule files.
import json
import re
import sys

import yaml
from snakemake_interface_executor_plugins.settings import DeploymentMethod

from analysis.campaign.adopt import effective_case_configs, finished_cases
from analysis.campaign.config import (
    checked_config,
    fmt,
    get_scene,
    scene_cases,
    workflow_path,
)
from analysis.dem.launch import mpi_launcher, mpiexec_beside

# every problem at once (schema and semantics) before any job is scheduled; then the
# schema's defaults are filled in (the schema is their only home)
_SCHEMA = workflow.source_path("../schemas/config.schema.yaml")
with open(_SCHEMA) as _schema:
    checked_config(config, yaml.safe_load(_schema), _SCHEMA)
SCENE_NAME, SCENE = get_scene(config)
CASES = {study: {case.name: case for case in cases} for study, cases in scene_cases(SCENE).items()}
#: the configuration slice of every DEM case: all that its trajectory depends on
#: published cases taken as finished (the scene's adopt_from, analysis.campaign.adopt) keep
#: the configuration they were run with, and rule adopt_mixture copies their fields files
CASE_CONFIGS, ADOPTED = effective_case_configs(SCENE)
RESULTS = f"results/{SCENE_NAME}"
if str(config.get("finished_only")).lower() == "true":  # the finished cases' analysis only
    CASES = finished_cases(CASES, ADOPTED, RESULTS)
ADOPTED_MIXTURES = sorted(ADOPTED.get("mixture", {}))


wildcard_constraints:
    case=r"theta[0-9.]+_[A-Za-z0-9._]+",


class RunOnly:
    """A rule parameter that changes how a job runs but not what it computes (interpreter,
    MPI launcher, checkpoint and progress intervals).

    Snakemake records a job's parameters and reruns the job when they change, but only
    values of built-in types (str, numbers, containers) are recorded; an instance of this
    class is not, so editing such a setting never reruns a finished case
    (tests/test_incremental.py checks it).  In a shell command it formats as its value.
    """

    def __init__(self, value):
        self.value = value

    def __str__(self):
        return str(self.value)

    def __format__(self, spec):
        return format(str(self.value), spec)


# ----------------------------------------------------------------------------- DEM jobs
_CONDA = DeploymentMethod.CONDA in workflow.deployment_settings.deployment_method
PYTHON = "python" if _CONDA else sys.executable
MPIEXEC = "mpiexec" if _CONDA else mpiexec_beside(sys.executable)
MPI_RANKS = int(SCENE["mpi_ranks"])
DEM_COMMAND = (
    "OMP_NUM_THREADS=1 {params.launcher} {params.python} -m analysis.dem.cli"
    " --case {params.case:q} --base {input.base:q} --fields {output.fields:q}"
    " --lammps-log {params.lammps_log:q} --checkpoint-dir {params.checkpoint_dir:q}"
    " --checkpoint-seconds {params.checkpoint_seconds} --progress-seconds {params.progress_seconds}"
)


def dem_params(study):
    """Parameters of the DEM job of ``study``. The case configuration is recorded (a change
    reruns the case); how it runs is RunOnly (not recorded)."""
    return dict(
        case=lambda w: json.dumps(CASE_CONFIGS[study][w.case], sort_keys=True),
        lammps_log=lambda w: f"{RESULTS}/logs/{study}/{w.case}.lammps.log",
        # not an output: Snakemake keeps it when a job fails, so a rerun resumes from it
        checkpoint_dir=lambda w: f"{RESULTS}/checkpoints/{study}/{w.case}",
        checkpoint_seconds=RunOnly(SCENE["checkpoint_seconds"]),
        progress_seconds=RunOnly(SCENE["progress_seconds"]),
        python=RunOnly(PYTHON),
        launcher=lambda w, resources: RunOnly(mpi_launcher(resources)),
    )


def mixture_start_files(wildcards):
    """Files a mixture's starts are built from (targeted starts, analysis.dem.targeted): the
    fitted rheology and the certified mixtures whose miss corrects the estimate, or the case's
    retarget record (the c(phi) law is in the case configuration itself); none for the other
    starts."""
    config = CASE_CONFIGS["mixture"][wildcards.case]
    continuum = config.get("continuum") or {}
    files = [continuum["rheology"]] if continuum.get("rheology") else []
    bracket = config.get("bracket") or {}
    files += list(bracket.get("target_from") or [])
    files += [bracket["retarget"]] if bracket.get("retarget") else []  # its own earlier pair
    return [workflow_path(path) for path in files]  # scene paths are from the repository root


def dem_processes(study, case):
    """Processes of a DEM job: 2 for a bracketed mixture (its two starts at once), else 1."""
    return 2 if CASE_CONFIGS[study][case].get("certification") == "bracket" else 1


def dem_threads(study):
    """Cores of the DEM jobs of ``study``: its MPI ranks, or a bracket's two processes."""
    return lambda w: 2 if dem_processes(study, w.case) > 1 else MPI_RANKS


def dem_resources(study):
    """MPI ranks (``tasks``), launcher (``mpi``) and cores of the DEM jobs of ``study``: a
    bracketed mixture runs its two starts as one process each, whatever ``mpi_ranks``."""
    return dict(
        tasks=lambda w: 1 if dem_processes(study, w.case) > 1 else MPI_RANKS,
        cpus_per_task=lambda w: dem_processes(study, w.case),  # per MPI rank (SLURM)
        **({"mpi": MPIEXEC} if MPI_RANKS > 1 else {}),
    )


def base_packing_file(wildcards=None):
    box = SCENE["box"]
    return (f"resources/base/base_Lx{fmt(box['length_x'])}_Lz{fmt(box['length_z'])}"
            f"_t{fmt(SCENE['base_thickness'])}_seed{SCENE['seed']}.npz")


def tracer_base_case(wildcards):
    return CASES["tracer"][wildcards.case].base_case


def all_targets():
    targets = []
    for study, cases in CASES.items():
        targets += [f"{RESULTS}/{study}/{name}/fields.nc" for name in cases]
    targets += [f"{RESULTS}/tracer/{name}/tracers.nc" for name in CASES.get("tracer", {})]
    targets += [f"{RESULTS}/continuum/{name}/prediction.nc" for name in CASES.get("mixture", {})]
    if SCENE.get("stability"):
        targets.append(f"{RESULTS}/stability/stability.nc")
    targets += analysis_targets()  # fits, comparison, figures (workflow/rules/analysis_inputs.smk)
    return targets


def print_estimate(workflow):
    """Print the cost estimate of the DEM jobs this run will execute (the onstart hook)."""
    from snakemake.logging import logger

    from analysis.campaign.cost_estimate import calibration, estimate, format_estimate

    dem_rules = {"simulate_base", "simulate_mixture", "simulate_tracer"}
    try:  # an estimate must never stop a run
        jobs = list(workflow.dag.needrun_jobs())
        pending = {f"{job.rule.name.removeprefix('simulate_')}/{job.wildcards.case}"
                   for job in jobs if job.rule.name in dem_rules}
        pending |= {"stability" for job in jobs if job.rule.name == "stability_study"}
        if pending:
            logger.info(format_estimate(estimate(config, SCENE_NAME, workflow.cores,
                                                 pending=pending, calib=calibration())))
    except Exception as error:
        logger.warning(f"cost estimate unavailable: {error}")
