"""Stop a DEM case at a safe step boundary on SIGTERM or SIGINT.

SLURM (at its ``--signal`` warning or its time limit), Snakemake's shutdown, ``kill`` and
Ctrl-C ask a job to stop with SIGTERM or SIGINT.  :func:`install` (called by
:mod:`analysis.dem.cli`) replaces Python's default reaction (exit at once, or
KeyboardInterrupt) by a note of the signal; the driver looks at the note between chunks of
its LAMMPS runs (:meth:`analysis.dem.chute.ChuteSimulation.run`), writes a checkpoint and
raises :class:`StoppedBySignal`.  A handler cannot run while LAMMPS is inside a ``run``
command (Python runs it when the command returns), which is why the runs are chunked.

On several MPI ranks the signal may reach any subset of the ranks (mpiexec forwards it,
SLURM sends it to every task): :func:`agreed` is a collective call that gives every
rank the same answer, so that all of them stop at the same step.
"""

from __future__ import annotations

import signal

import numpy as np

#: the signals that stop a case with a checkpoint
STOP_SIGNALS = (signal.SIGTERM, signal.SIGINT)
_received: list[int] = []


def _note(signum, _frame) -> None:
    _received.append(signum)


def install() -> None:
    """Note SIGTERM and SIGINT instead of dying (main thread only), and unblock them (a
    bracket's starts begin with them blocked, so that one sent before this call waits
    for it: :mod:`analysis.dem.bracket`)."""
    for signum in STOP_SIGNALS:
        signal.signal(signum, _note)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, STOP_SIGNALS)


def pending() -> int:
    """The first stop signal noted so far in this process (0: none)."""
    return _received[0] if _received else 0


def request(signum: int) -> None:
    """Note ``signum`` as if it had arrived (the driver stops at its next chunk boundary)."""
    _received.append(signum)


def agreed(comm, seconds: float) -> tuple[int, float]:
    """The signal that asked this job to stop (0: none) and the longest of ``seconds`` (the
    wall time of the chunk just run), the same on every rank of ``comm`` (a collective
    call: every rank makes it at the same step; ``comm`` None: one process)."""
    local = np.array([_received[0] if _received else 0, seconds], dtype=float)
    if comm is not None:
        from mpi4py import MPI  # noqa: PLC0415 - only with a communicator

        agreed_values = np.empty_like(local)
        comm.Allreduce(local, agreed_values, op=MPI.MAX)
        local = agreed_values
    return int(local[0]), float(local[1])


def signal_name(signum: int) -> str:
    """``SIGTERM`` for 15, and so on."""
    try:
        return signal.Signals(signum).name
    except ValueError:
        return f"signal {signum}"


class StoppedBySignal(Exception):
    """The case stopped on a signal after writing a checkpoint (or without one: no
    checkpoint folder); the process should exit with :attr:`exit_status`."""

    def __init__(self, signum: int, message: str):
        super().__init__(message)
        self.signum = signum

    @property
    def exit_status(self) -> int:
        """128 + the signal number, the shell's convention for a job ended by a signal."""
        return 128 + self.signum
