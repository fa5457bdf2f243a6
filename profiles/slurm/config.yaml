# Snakemake profile for a SLURM cluster (snakemake-executor-plugin-slurm, a dependency of the
# project).  From the project directory, on a login node:
#
#   snakemake --profile profiles/slurm --config scene=reference_mixtures
#
# Every rule becomes one SLURM job (sbatch) with the rule's resources: mem_mb, runtime
# (minutes), cpus_per_task, and for DEM cases on several MPI ranks (a scene's `mpi_ranks`)
# tasks (--ntasks) and mpi (the launcher run inside the job).  Add cluster settings on the
# command line or in a copy of this file, e.g.
#   default-resources: {slurm_account: myproject, slurm_partition: compute}
#   set-resources: {simulate_mixture: {mpi: "srun --mpi=pmi2"}}
# On a cluster without job accounting (`sacct` answers "Slurm accounting storage is
# disabled") add --slurm-status-command squeue (jobs are then followed with squeue, which
# sees a finished job for MinJobAge seconds: keep MinJobAge above three times
# --slurm-init-seconds-before-status-checks) and --slurm-no-account.
executor: slurm
jobs: 100
# the outputs of a job written on a compute node may show up late on the login node
latency-wait: 60
printshellcmds: true
rerun-incomplete: true
# every rule has mem_mb and runtime; these cover anything added without them
default-resources:
  mem_mb: 1000
  runtime: 60
# DEM cases: SIGTERM 180 s before the time limit (SLURM may send it up to 60 s earlier),
# so that the case checkpoints and exits (it answers within ~5 s plus one checkpoint write)
# long before SLURM's SIGTERM + KillWait (30 s) + SIGKILL at the limit.  No "B:": the
# signal goes to every process of the job steps, the case's Python (or its MPI ranks)
# included; with B: it would reach only the batch shell, which does not pass it on.
# A job stopped this way fails; running the same snakemake command again resumes the case
# from its checkpoint.  Keep these entries when overriding set-resources.
set-resources:
  simulate_base:
    slurm_extra: "'--signal=TERM@180'"
  simulate_mixture:
    slurm_extra: "'--signal=TERM@180'"
  simulate_tracer:
    slurm_extra: "'--signal=TERM@180'"
