"""How the workflow launches a DEM job: the MPI launcher of a job with several tasks.

Read by the Snakefile (``workflow/rules/common.smk``), so it imports nothing heavy.
"""

from __future__ import annotations

from pathlib import Path


def mpiexec_beside(python: str) -> str:
    """The ``mpiexec`` of the environment of ``python`` (the mpich wheel puts it in its bin/),
    else whatever ``mpiexec`` the PATH finds."""
    candidate = Path(python).with_name("mpiexec")
    return str(candidate) if candidate.exists() else "mpiexec"


def mpi_launcher(resources) -> str:
    """Command prefix ``<mpi> -n <tasks>`` of a job with ``tasks`` > 1, empty for one task.

    ``resources`` are a Snakemake job's resources (anything with ``get``); several tasks
    without an ``mpi`` launcher is an error rather than N copies of the same case.
    """
    tasks = int(resources.get("tasks", 1) or 1)
    if tasks <= 1:
        return ""
    mpi = resources.get("mpi")
    if not mpi:
        raise ValueError(f"{tasks} MPI tasks requested without the resource `mpi` (the "
                         "launcher, e.g. --set-resources RULE:mpi=mpiexec)")
    return f"{mpi} -n {tasks}"
