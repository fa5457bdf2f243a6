"""Command line of one DEM case: ``python -m analysis.dem.cli`` (what the simulate rules run).

The same arguments as :func:`analysis.dem.run.run_case`.  The case is its configuration
(:func:`analysis.campaign.config.case_config`: the slice of a scene that determines the case), as
JSON text or as the path of a JSON file::

    python -m analysis.campaign case --scene test --study base --case theta25_mu0.5 > case.json
    python -m analysis.dem.cli --case case.json \\
        --base resources/base/base_Lx6_Lz6_t1.2_seed7.npz --fields fields.nc

On several MPI ranks every rank runs this module (``mpiexec -n 2 python -m analysis.dem.cli
...``; LAMMPS then runs on ``MPI.COMM_WORLD``) and rank 0 writes the outputs.  Rank 0 logs
to stderr at INFO level, the other ranks only warnings and errors.  An exception on any rank
aborts the whole MPI job (``MPI_Abort``), so that no rank is left waiting in a collective
call.

SIGTERM or SIGINT (SLURM's warning signal or time limit, Snakemake's shutdown, Ctrl-C) stop
the case at the next chunk boundary of its LAMMPS run with a checkpoint in
``--checkpoint-dir`` (:mod:`analysis.dem.signals`); the process exits with 128 + the
signal number and the same command resumes the case.
"""

from __future__ import annotations

import argparse
import json
import logging
import math
import sys
from pathlib import Path

from analysis.dem import signals
from analysis.dem.lammps_loader import mpi_communicator
from analysis.dem.run import run_case

LOG = logging.getLogger("analysis.dem.cli")


def load_json(text: str) -> dict:
    """``text`` itself when it is a JSON object, else the contents of the file it names."""
    stripped = text.strip()
    if stripped.startswith("{"):
        return json.loads(stripped)
    path = Path(text)
    if not path.exists():
        raise argparse.ArgumentTypeError(f"{text!r} is neither a JSON object nor a file")
    return json.loads(path.read_text())


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m analysis.dem.cli",
                                description="Run one DEM case (base, mixture or tracer).")
    p.add_argument("--case", type=load_json, required=True,
                   help="the case configuration (analysis.campaign.config.case_config): JSON text "
                        "or a JSON file")
    p.add_argument("--base", required=True, help="rough base packing (.npz)")
    p.add_argument("--fields", required=True, help="output fields.nc")
    p.add_argument("--restart-in", help="steady state of the base flow (tracer cases)")
    p.add_argument("--restart-out", help="write the final state here (base cases)")
    p.add_argument("--tracers-out", help="output tracers.nc (tracer cases)")
    p.add_argument("--base-fields", help="fields.nc of the base case (tracer cases)")
    p.add_argument("--lammps-log", help="LAMMPS' own log file")
    p.add_argument("--checkpoint-dir", help="checkpoint here and resume from the latest one")
    p.add_argument("--checkpoint-seconds", type=float, default=math.inf,
                   help="wall seconds between checkpoints (default: only at the end of the "
                        "spin-up and of equilibration)")
    p.add_argument("--progress-seconds", type=float, default=math.inf,
                   help="wall seconds between progress lines (default: none)")
    return p


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    comm = mpi_communicator()
    rank, size = (0, 1) if comm is None else (comm.Get_rank(), comm.Get_size())
    prefix = f"[rank {rank}/{size}] " if size > 1 else ""
    logging.basicConfig(stream=sys.stderr, level=logging.INFO if rank == 0 else logging.WARNING,
                        format=f"%(asctime)s %(levelname)s {prefix}%(message)s")
    LOG.info("DEM case %s on %d MPI rank(s): %s", args.case.get("name"), size,
             json.dumps(args.case, sort_keys=True))
    signals.install()
    try:
        run_case(args.case, args.base, args.fields, restart_in=args.restart_in,
                 restart_out=args.restart_out, tracers_out=args.tracers_out,
                 base_fields=args.base_fields, lammps_log=args.lammps_log,
                 checkpoint_dir=args.checkpoint_dir,
                 checkpoint_seconds=args.checkpoint_seconds,
                 progress_seconds=args.progress_seconds)
    except signals.StoppedBySignal as stop:  # every rank stopped at the same step
        LOG.error("%s", stop)
        return stop.exit_status
    except BaseException:
        if size > 1:
            LOG.exception("aborting all %d ranks", size)
            sys.stderr.flush()
            comm.Abort(1)
        raise
    return 0


if __name__ == "__main__":
    sys.exit(main())
